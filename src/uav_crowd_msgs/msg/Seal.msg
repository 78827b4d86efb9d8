# Who sent a message and proof of it (uav_crowd_common.security.guard; README "Keys and policy").
# signature over framing.signed_bytes(signer, seq, name, a newline, canonical(message), bound):
# canonical = compact JSON of the type name and every field but this seal; bound = what else it
# covers (a service reply: the SHA-256 of its request, so it answers that request only).
# Ed25519 under the signer's enclave key; on a "uav_mac" name of the policy (UAV actions and
# route requests) what a UAV sends is HMAC-SHA256 under its MAC key instead; on a "uav_tags"
# name (tick, assignments) each UAV checks its own tag (tag_for, tags) instead. Empty: unsigned.
string signer               # enclave id: world, orchestrator, planner, uav_<i>; empty: unsigned
uint64 seq                  # wall-clock microseconds at sealing, strictly increasing per (signer, name)
string signature            # hex: Ed25519 128 chars, HMAC-SHA256 64 chars
string[] tag_for            # a "uav_tags" broadcast (tick, assignments): the UAVs tagged, id order
uint8[] tags                # 16 bytes each, in tag_for's order: HMAC-SHA256 under the pair key of
                            # signer and that UAV, over SHA-256 of the signed bytes (security/tags.py)
