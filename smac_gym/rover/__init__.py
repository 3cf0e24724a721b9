"""The rover and its world: the Gymnasium env and what it is built from.

- `smac_gym.rover.assets`: where the URDF models are found;
- `smac_gym.rover.geometry`: the rover's geometry read from its URDF (the one
  source of truth), and its forward kinematics;
- `smac_gym.rover.terrain`: courses (presets and user profiles);
- `smac_gym.rover.ground`: contact parameters of the ground (friction, compliance);
- `smac_gym.rover.sim`: the PyBullet world (one client per env);
- `smac_gym.rover.sensors`: IMU, suspension-angle and encoder readings with noise;
- `smac_gym.rover.reward`: the reward's named terms;
- `smac_gym.rover.env`: `RoverEnv`, registered as ``smac_gym/RockerBogie-v0`` and
  ``smac_gym/Crab-v0``.

Importing this package does not import PyBullet; `smac_gym.rover.sim` does.
"""
