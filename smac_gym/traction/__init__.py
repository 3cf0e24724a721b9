"""Contact-angle traction control (Iagnemma & Dubowsky): the estimator, the filter on its
angles, and the controller.

numpy only (numba, where installed, compiles the estimator's update): it reads the
rover's geometry and kinematics (`smac_gym.rover`), and nothing of the simulator,
the env or SMAC.  `smac_gym.policies.traction` makes a
policy of it.
"""
