"""The ROS 2 stack: thin rclpy shells around the numerical core.

Modules here import rclpy; nothing in the core (``plant_sim``, ``auv_formation`` outside this
package) does. ``topics`` (the graph as data), ``guard`` (who may command a vehicle, over
endpoint lists), ``roles`` (which class a role runs under each timing policy) and ``count`` do
not need rclpy at import time.
"""
