"""ffsr_nodes: rclpy nodes of the ffsr suite, thin adapters over ffsr_core."""
