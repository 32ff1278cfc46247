"""The message definitions of railtwin_msgs, linked here so the ROS-free bag tools can read them."""
