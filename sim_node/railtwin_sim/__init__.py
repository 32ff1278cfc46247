"""sim_node: the railtwin twin as a ROS 2 node (a thin adapter of ``railtwin.twin``)."""
