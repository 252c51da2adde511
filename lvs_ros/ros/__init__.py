"""What the nodes share over rclpy: parameter schemas and their validation, message checks, CDR
image access, stamps, QoS, diagnostics and spinning. The nodes themselves live in lvs_ros.nodes."""
