# One node's refused messages so far (uav_crowd_common.security.guard REASONS), on
# /security/refusals whenever they change, and again to a new subscriber (a late world, the
# recorder); the world prints them with the metrics table and records them.
builtin_interfaces/Time stamp
string node                 # the node (enclave id) that refused them
string[] reasons            # unsigned, unknown_signer, not_permitted, bad_field, bad_signature,
                            # replayed, stale, rate_limited, foreign_endpoint, out_of_range,
                            # oversized (guard.REASONS, in that order)
uint64[] counts             # one per reason, since the node started
Seal seal                   # signer, sequence, signature (Seal.msg)
