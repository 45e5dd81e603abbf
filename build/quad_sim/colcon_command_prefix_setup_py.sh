# generated from colcon_core/shell/template/command_prefix.sh.em
. "/work/main/install/quad_core/share/quad_core/package.sh"
