"""ROS 2 adapters of the railtwin core: thin, with the logic in ``railtwin``."""
