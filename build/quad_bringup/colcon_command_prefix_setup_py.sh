# generated from colcon_core/shell/template/command_prefix.sh.em
. "/work/main/install/quad_core/share/quad_core/package.sh"
. "/work/main/install/quad_control/share/quad_control/package.sh"
. "/work/main/install/quad_recorder/share/quad_recorder/package.sh"
. "/work/main/install/quad_sim/share/quad_sim/package.sh"
. "/work/main/install/quad_topology/share/quad_topology/package.sh"
. "/work/main/install/quad_estimator/share/quad_estimator/package.sh"
. "/work/main/install/quad_offline/share/quad_offline/package.sh"
