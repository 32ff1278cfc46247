"""railtwin core: layout, physics, signal processing and bag I/O, free of ROS.

Nothing in this package imports rclpy or generated message modules; the ROS nodes in
``railtwin_ros``, ``railtwin_sim`` and ``railtwin_analysis`` adapt it.
"""

from __future__ import annotations

__version__ = '0.1.0'
