"""Converters from public real-robot data sets to ROS 2 MCAP recordings (one CLI per data set)."""
