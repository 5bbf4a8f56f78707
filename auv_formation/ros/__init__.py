"""The ROS 2 stack: thin rclpy shells around the numerical core.

Modules here import rclpy; nothing in the core (``plant_sim``, ``auv_formation`` outside this
package) does. ``topics`` (the graph as data) and ``count`` do not need rclpy at import time.
"""
