"""Digital twin: JSBSim 6-DOF flight of an ALIP reference with flex, slosh, wind and a tracker."""
