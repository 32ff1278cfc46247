"""analysis_node: the railtwin analysis on ROS 2 (a thin adapter of ``railtwin.analysis``)."""
