//! Stewart-platform plant: kinematics, dynamics, actuators, integrators.
