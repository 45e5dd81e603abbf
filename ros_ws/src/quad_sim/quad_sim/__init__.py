"""6-DOF quadrotor simulator: pure dynamics core, simulator node and the /clock source."""
