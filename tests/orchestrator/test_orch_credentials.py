"""Credentials: secrets from file/env, token binding, signed messages, replay."""
import pytest

from edge_orchestrator.core import credentials as cr
from edge_orchestrator.core.validation import Rejected


def test_secret_sources(tmp_path):
    f = tmp_path / "secret"
    f.write_bytes(b"x" * 32 + b"\n")
    assert cr.load_secret(env={cr.SECRET_FILE_ENV: str(f)}) == b"x" * 32
    assert cr.load_secret(env={cr.SECRET_ENV: "y" * 20}) == b"y" * 20
    with pytest.raises(ValueError):
        cr.load_secret(env={})
    with pytest.raises(ValueError):
        cr.load_secret(env={cr.SECRET_ENV: "short"})
    assert cr.make_throwaway_secret() != cr.make_throwaway_secret()


def _reason(fn):
    with pytest.raises(Rejected) as exc:
        fn()
    return exc.value.reason


def test_token_binding():
    ca = cr.CredentialAuthority(cr.make_throwaway_secret())
    cred = ca.issue("uav1", 3.0)
    assert ca.verify_token(cred.token, "uav1") == cred.message_key
    assert _reason(lambda: ca.verify_token(cred.token, "uav2")) == "id_mismatch"
    assert _reason(lambda: ca.verify_token(None, "uav1")) == "unsigned"
    forged = cred.token.replace("uav1", "uav2")
    assert _reason(lambda: ca.verify_token(forged, "uav2")) == "bad_token"
    other = cr.CredentialAuthority(cr.make_throwaway_secret())
    assert _reason(lambda: other.verify_token(cred.token, "uav1")) == "bad_token"
    assert _reason(lambda: ca.verify_token("garbage", "uav1")) == "bad_token"


def test_message_signature_and_replay():
    ca = cr.CredentialAuthority(cr.make_throwaway_secret())
    key = ca.issue("uav1", 0.0).message_key
    sig = cr.sign_message(key, "uav1", 5, b"hello")
    assert cr.verify_message(key, "uav1", 5, b"hello", sig, last_seq=4) == 5
    assert _reason(lambda: cr.verify_message(key, "uav1", 5, b"hello", sig, 5)) == "replayed"
    assert _reason(lambda: cr.verify_message(key, "uav1", 5, b"hellO", sig, 4)) == "bad_signature"
    assert _reason(lambda: cr.verify_message(key, "uav1", 6, b"hello", sig, 4)) == "bad_signature"
    assert _reason(lambda: cr.verify_message(key, "uav2", 5, b"hello", sig, 4)) == "bad_signature"
    assert _reason(lambda: cr.verify_message(key, "uav1", 5, b"hello", None, 4)) == "unsigned"
