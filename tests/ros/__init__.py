"""Tests that start real ROS 2 nodes (rclpy processes over real DDS, each in its own domain)."""
