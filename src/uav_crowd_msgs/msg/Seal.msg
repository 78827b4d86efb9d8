# Who sent a message and proof of it (uav_crowd_common.security; README "Keys and policy").
# signature = Ed25519(signer's enclave key, framing(signer, seq, name | type | canonical fields))
# where canonical fields are every field of the message but this seal. Empty when unsigned.
string signer               # enclave id: world, orchestrator, planner, uav_<i>; empty: unsigned
uint64 seq                  # strictly increasing per (signer, topic or service)
string signature            # hex Ed25519 signature, 128 chars
string[] tag_for            # a "uav_tags" broadcast (tick, assignments): the UAVs tagged, id order
uint8[] tags                # 16 bytes each, in tag_for's order: HMAC-SHA256 under the pair key of
                            # signer and that UAV, over SHA-256 of the signed bytes (security/tags.py)
