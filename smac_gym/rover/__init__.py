"""The rover and its world: the Gymnasium env and what it is built from.

- `smac_gym.rover.assets`: where the URDF models are found;
- `smac_gym.rover.geometry`: the rover's geometry read from its URDF (the one
  source of truth), and its forward kinematics;
- `smac_gym.rover.kinematics`: the suspension's planar kinematics (wheel centres and
  their rates from pitch and suspension angles), read by SMAC and traction control;
- `smac_gym.rover.jit`: optional compilation by numba (the ``fast`` extra);
- `smac_gym.rover.terrain`: courses (presets and user profiles);
- `smac_gym.rover.ground`: contact parameters of the ground (friction, compliance);
- `smac_gym.rover.world`: building the PyBullet world (the course's heightfield, the
  rover's URDF);
- `smac_gym.rover.sim`: `RoverSim`, the PyBullet world stepped (one client per env);
- `smac_gym.rover.state`: what it reports (`RoverState`, `StepResult`, `GroundTruth`),
  plain data, and the gravities (`GRAVITIES`);
- `smac_gym.rover.contact_truth`: the true contact angles under the wheels;
- `smac_gym.rover.soil`, `soil_track`, `soil_coupling`: the soil model, the soil
  under the wheels and its forces applied at every physics step;
- `smac_gym.rover.wheel`: a wheel as the soil model sees it (`Wheel`, with grousers);
- `smac_gym.rover.rig`: one wheel on soil in PyBullet (the single-wheel test);
- `smac_gym.rover.sensors`: IMU, suspension-angle and encoder readings with noise;
- `smac_gym.rover.reward`: the reward's named terms;
- `smac_gym.rover.env`: `RoverEnv`, registered as ``smac_gym/RockerBogie-v0`` and
  ``smac_gym/Crab-v0``.

Importing this package does not import PyBullet; `sim`, `world`, `soil_coupling` and
`rig` do.
"""
