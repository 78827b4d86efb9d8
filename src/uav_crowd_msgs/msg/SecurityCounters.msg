# One node's refused messages so far (uav_crowd_common.security.guard reasons), on
# /security/refusals whenever they change; the world prints them with the metrics table.
builtin_interfaces/Time stamp
string node                 # the node (enclave id) that refused them
string[] reasons            # unsigned, unknown_signer, not_permitted, bad_field, bad_signature,
                            # replayed, stale, rate_limited, foreign_endpoint
uint64[] counts             # one per reason, since the node started
Seal seal                   # signer, sequence, signature (Seal.msg)
