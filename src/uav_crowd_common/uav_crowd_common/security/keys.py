"""Ed25519 keys (the `cryptography` package): an enclave's signing key and its public half;
and the UAVs' MAC keys (HMAC-SHA256), which only a UAV and the infrastructure hold."""
from __future__ import annotations

import hashlib
import hmac
import os
import secrets

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

SIGNATURE_HEX = 128   # 64 bytes
MAC_HEX = 64          # HMAC-SHA256: 32 bytes


def generate() -> Ed25519PrivateKey:
    return Ed25519PrivateKey.generate()


def public_hex(key) -> str:
    """The raw public key in hex, of a private key or of a public one."""
    public = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    return public.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw).hex()


def public_from_hex(text: str) -> Ed25519PublicKey:
    return Ed25519PublicKey.from_public_bytes(bytes.fromhex(text))


def sign(key: Ed25519PrivateKey, data: bytes) -> str:
    return key.sign(data).hex()


def verify(public: Ed25519PublicKey, signature: str, data: bytes) -> bool:
    """True when `signature` (hex) is public's over data; never raises on bad input."""
    if not isinstance(signature, str) or len(signature) != SIGNATURE_HEX:
        return False
    try:
        public.verify(bytes.fromhex(signature), data)
    except (InvalidSignature, ValueError):
        return False
    return True


def generate_mac_key() -> bytes:
    return secrets.token_bytes(32)


def mac(key: bytes, data: bytes) -> str:
    return hmac.new(key, data, hashlib.sha256).hexdigest()


def verify_mac(key: bytes, tag: str, data: bytes) -> bool:
    """True when `tag` (hex) is key's MAC over data (constant-time); never raises."""
    if not isinstance(tag, str) or len(tag) != MAC_HEX:
        return False
    return hmac.compare_digest(mac(key, data), tag)


def write_private(path: str, key: Ed25519PrivateKey) -> None:
    """PEM (PKCS8, unencrypted), created with mode 0600: only the owner reads it."""
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                            serialization.NoEncryption())
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as fh:
        fh.write(pem)


def read_private(path: str) -> Ed25519PrivateKey:
    with open(path, "rb") as fh:
        key = serialization.load_pem_private_key(fh.read(), password=None)
    if not isinstance(key, Ed25519PrivateKey):
        raise ValueError(f"{path}: not an Ed25519 private key")
    return key
