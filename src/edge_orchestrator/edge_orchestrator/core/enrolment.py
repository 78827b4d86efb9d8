"""Enrolment into a keystore (uav_crowd_common.security.keystore): the HMAC side of the keys.

At keystore creation the orchestrator's enclave gets the operator secret and each UAV's
enclave a Credential issued under it (token + message key), so a UAV holds its own key only
and cannot mint another UAV's token, as it could while every agent read the shared secret.
"""
from __future__ import annotations

import json
from typing import Callable, Mapping, Optional

from uav_crowd_common import names
from uav_crowd_common.security.framing import next_seq

from .credentials import Credential, CredentialAuthority, make_throwaway_secret
from .messages import Participant

CREDENTIAL_FILE = "credential.json"
SECRET_FILE = "operator_secret"


def enrolment(secret: Optional[bytes] = None) -> Callable[[str], Mapping[str, bytes]]:
    """The keystore's `enrol` hook: the secret for the orchestrator, a credential per UAV."""
    secret = secret or make_throwaway_secret()
    authority = CredentialAuthority(secret)

    def files(identity: str) -> dict:
        if identity == names.NODE_ORCHESTRATOR:
            return {SECRET_FILE: secret}
        if names.agent_index(identity) is None:
            return {}
        c = authority.issue(identity, 0.0)
        doc = {"uav_id": c.uav_id, "issued_at": c.issued_at, "nonce": c.nonce, "token": c.token,
               "message_key": c.message_key.hex()}
        return {CREDENTIAL_FILE: json.dumps(doc, sort_keys=True).encode()}
    return files


def credential_from(keystore) -> Optional[Credential]:
    raw = keystore.read(CREDENTIAL_FILE)
    if raw is None:
        return None
    d = json.loads(raw)
    return Credential(d["uav_id"], float(d["issued_at"]), d["nonce"], d["token"],
                      bytes.fromhex(d["message_key"]))


def secret_from(keystore) -> Optional[bytes]:
    raw = keystore.read(SECRET_FILE)
    return raw.strip() if raw is not None else None


class TimedParticipant(Participant):
    """A Participant whose sequence is the wall clock's microseconds (or one more than the
    last, when later), as a seal's: receivers can refuse reports of an earlier launch."""

    def sign(self, body: dict, seq: Optional[int] = None):
        if seq is None:
            self.seq = seq = next_seq(self.seq)
        return super().sign(body, seq)
