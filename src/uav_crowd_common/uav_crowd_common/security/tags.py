"""Per-recipient tags on a broadcast, so that a UAV checks one HMAC instead of one Ed25519 verify.

The world's tick and the orchestrator's assignments reach every UAV at every tick, and an
Ed25519 verify (about 0.1-0.2 ms here) in each of N agent processes was most of the signing
cost of a tick. Such a message keeps its Ed25519 signature, which every receiver can check,
and also carries one tag per UAV: HMAC-SHA256, truncated to 128 bits, under a key that only
that UAV and the broadcaster hold (keystore.py makes one key per broadcaster-UAV pair), over
SHA-256 of the same signed bytes. A UAV that finds its own tag checks that, and nothing else:
no other UAV, and no other infrastructure node, holds its key with that broadcaster, so none
can make a tag it accepts, which is what the signature would give it. The tag list itself is
not signed: a receiver looks up its own entry, and removing it only sends that receiver back
to the signature.
"""
from __future__ import annotations

import hashlib
import hmac
from typing import Mapping, Optional, Sequence

TAG_BYTES = 16


def digest(data: bytes) -> bytes:
    """What every tag of one message is computed over: hashed once, however many recipients."""
    return hashlib.sha256(data).digest()


def tag(key: bytes, data_digest: bytes) -> bytes:
    return hmac.new(key, data_digest, hashlib.sha256).digest()[:TAG_BYTES]


def make(keys: Mapping[str, bytes], data: bytes) -> tuple:
    """(recipient ids, their tags concatenated) for every recipient key, in id order."""
    d = digest(data)
    ids = sorted(keys)
    return ids, b"".join(tag(keys[i], d) for i in ids)


def check(key: bytes, me: str, tag_for: Sequence[str], tags: bytes, data_digest: bytes) -> Optional[bool]:
    """True: `me`'s tag is key's over the data of `data_digest` (digest()); False: it is there
    and wrong (or the tags malformed); None: no tag for `me` (the signature decides)."""
    try:
        i = list(tag_for).index(me)
    except ValueError:
        return None
    raw = bytes(tags[i * TAG_BYTES:(i + 1) * TAG_BYTES])
    if len(raw) != TAG_BYTES or len(tags) != TAG_BYTES * len(tag_for):
        return False
    return hmac.compare_digest(tag(key, data_digest), raw)
