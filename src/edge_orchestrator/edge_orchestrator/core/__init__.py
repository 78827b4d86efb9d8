"""edge_orchestrator core (no rclpy): registry, task pool, dispatch (Eqs. 11-14),
incentives (Eqs. 1-6), the reliability record, dropout handling and the metrics."""
