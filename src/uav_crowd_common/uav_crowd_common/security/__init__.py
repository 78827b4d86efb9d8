"""The application-level control plane guard (DDS-Security/SROS2 is not in the PyPI wheels).

A keystore (keystore.py) holds one Ed25519 enclave key per participant and a policy file
(policy.py) saying which identity may publish or serve each name; every state-changing
message carries a Seal (signer, seq, signature) made and checked by guard.Guard over the
canonical encoding of framing.py. Nothing here imports rclpy; uav_crowd_common.secure_node
is the thin ROS side every node calls.
"""
