# The payments of one episode, with their total (eq. 5) and fairness (eq. 6).
builtin_interfaces/Time stamp
uint32 episode
PaymentRecord[] records
float64 total_payment       # P, eq. (5)
float64 gini                # G, eq. (6), 0..1
Seal seal                   # signer, sequence, signature (Seal.msg)
