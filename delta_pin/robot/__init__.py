"""The robot: its parameters, closed-form kinematics, its description files (URDF, Extended-URDF
YAML, SRDF, MJCF) and the Pinocchio model with its loop closures."""
