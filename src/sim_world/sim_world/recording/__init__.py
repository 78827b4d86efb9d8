"""MCAP recording and replay in rosbag2's layout. schema, writer, bagio and summary need no rclpy;
recorder and replay do (import them by module)."""
