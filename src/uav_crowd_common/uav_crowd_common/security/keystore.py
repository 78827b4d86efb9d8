"""A keystore directory in SROS2's shape: an operator root and one enclave per participant.

    DIR/policy.json                 who may publish/request/serve what (policy.py)
    DIR/public/identities.json      id -> role, Ed25519 public key; signed by the root:
    DIR/public/identities.sig       hex Ed25519 signature of the root over identities.json
    DIR/operator/root.key           the root's private key: the operator's only, never a node's
    DIR/enclaves/<id>/key.pem       the enclave's private key (0600)
    DIR/enclaves/<id>/root.pub      the root public key the enclave trusts
    DIR/enclaves/<uav>/mac.key      the UAV's MAC key (32 bytes, 0600): what it sends on
                                    a "uav_mac" name (policy.py) carries HMAC-SHA256, not Ed25519
    DIR/enclaves/<infra>/uav_mac.json   every UAV's MAC key, for world, orchestrator, planner
    DIR/enclaves/<id>/uav_tags.json the pair keys of its broadcasts' per-UAV tags (tags.py): a
                                    broadcaster (world, orchestrator) holds one per UAV, a UAV
                                    one per broadcaster; no third enclave holds a pair's key
    DIR/enclaves/<id>/...           files an enrolment adds (a UAV's credential, the
                                    orchestrator's operator secret)
A node given DIR and its enclave id reads only its own enclave, the public part and the
policy. Copying just those to a machine is a real deployment; a launch on one machine
shares one directory, as SROS2's demos do.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Callable, Mapping, Optional

from uav_crowd_common import names
from uav_crowd_common.security import keys
from uav_crowd_common.security.policy import Policy, default_policy

KEYSTORE_ENV = "UAV_CROWD_KEYSTORE"    # as ROS_SECURITY_KEYSTORE
MAC_KEY_FILE, UAV_MAC_FILE, TAG_KEY_FILE = "mac.key", "uav_mac.json", "uav_tags.json"
BROADCASTERS = (names.NODE_WORLD, names.NODE_ORCHESTRATOR)   # what they send reaches every UAV
ROLES = {names.NODE_WORLD: "world", names.NODE_ORCHESTRATOR: "orchestrator",
         names.NODE_PLANNER: "planner"}


def role_of(identity: str) -> str:
    return ROLES.get(identity) or ("uav" if names.agent_index(identity) is not None else "observer")


@dataclass(frozen=True)
class Identity:
    """An enclave as its node holds it: id, role and the private key (never printed)."""
    id: str
    role: str
    key: object

    def __repr__(self) -> str:
        return f"Identity({self.id!r}, role {self.role!r})"


@dataclass(frozen=True)
class Directory:
    """Every identity's role and public key, checked against the root's signature."""
    roles: Mapping[str, str]
    public: Mapping[str, object]


def _identities_bytes(doc: dict) -> bytes:
    return json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()


def create_keystore(path: str, identities: list, policy: Optional[Policy] = None,
                    enrol: Optional[Callable[[str], Mapping[str, bytes]]] = None) -> None:
    """Make the keystore at `path` (absent or empty) for `identities` (enclave ids);
    `enrol(id)` returns extra files {name: bytes} for that enclave (written 0600)."""
    if os.path.exists(path) and os.listdir(path):
        raise ValueError(f"keystore: {path} exists and is not empty")
    for sub in ("public", "operator", "enclaves"):
        os.makedirs(os.path.join(path, sub), exist_ok=True)
    os.chmod(os.path.join(path, "operator"), 0o700)
    root = keys.generate()
    keys.write_private(os.path.join(path, "operator", "root.key"), root)
    doc = {"version": 1, "root": keys.public_hex(root), "identities": {}}
    macs = {i: keys.generate_mac_key() for i in identities if role_of(i) == "uav"}
    pairs = {(b, u): keys.generate_mac_key() for b in BROADCASTERS if b in identities for u in macs}
    for ident in identities:
        enclave = os.path.join(path, "enclaves", ident)
        os.makedirs(enclave, mode=0o700)
        key = keys.generate()
        keys.write_private(os.path.join(enclave, "key.pem"), key)
        with open(os.path.join(enclave, "root.pub"), "w") as fh:
            fh.write(doc["root"] + "\n")
        files = dict(enrol(ident) if enrol else {})
        if ident in macs:
            files[MAC_KEY_FILE] = macs[ident]
        elif ident in ROLES:
            files[UAV_MAC_FILE] = json.dumps({u: k.hex() for u, k in macs.items()}).encode()
        tag_keys = {(u if b == ident else b): k.hex() for (b, u), k in pairs.items() if ident in (b, u)}
        if tag_keys:
            files[TAG_KEY_FILE] = json.dumps(tag_keys, sort_keys=True).encode()
        for name, data in files.items():
            fd = os.open(os.path.join(enclave, name), os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        doc["identities"][ident] = {"role": role_of(ident), "public_key": keys.public_hex(key)}
    with open(os.path.join(path, "public", "identities.json"), "wb") as fh:
        fh.write(_identities_bytes(doc))
    with open(os.path.join(path, "public", "identities.sig"), "w") as fh:
        fh.write(keys.sign(root, _identities_bytes(doc)) + "\n")
    (policy or default_policy()).save(os.path.join(path, "policy.json"))


def system_identities(n_uavs: int) -> list:
    return [names.NODE_WORLD, names.NODE_ORCHESTRATOR, names.NODE_PLANNER] + [
        names.agent_name(i) for i in range(n_uavs)]


class Keystore:
    """Read side of a keystore directory, for one enclave."""

    def __init__(self, path: str, enclave: str):
        self.path, self.enclave = path, enclave
        self.enclave_dir = os.path.join(path, "enclaves", enclave)
        if not os.path.isdir(self.enclave_dir):
            raise ValueError(f"keystore: {path} has no enclave {enclave!r}")

    def identity(self) -> Identity:
        key = keys.read_private(os.path.join(self.enclave_dir, "key.pem"))
        return Identity(self.enclave, role_of(self.enclave), key)

    def directory(self) -> Directory:
        with open(os.path.join(self.enclave_dir, "root.pub")) as fh:
            root = keys.public_from_hex(fh.read().strip())
        with open(os.path.join(self.path, "public", "identities.json"), "rb") as fh:
            raw = fh.read()
        with open(os.path.join(self.path, "public", "identities.sig")) as fh:
            sig = fh.read().strip()
        doc = json.loads(raw)
        if not keys.verify(root, sig, _identities_bytes(doc)):
            raise ValueError(f"keystore: {self.path}/public/identities.json is not signed by "
                             "the root this enclave trusts")
        ids = doc["identities"]
        return Directory({i: d["role"] for i, d in ids.items()},
                         {i: keys.public_from_hex(d["public_key"]) for i, d in ids.items()})

    def mac_keys(self) -> dict:
        """uav id -> MAC key this enclave holds: a UAV its own, the infrastructure every UAV's,
        none in a keystore made before MAC keys (its policy names no "uav_mac" scheme)."""
        own, table = self.read(MAC_KEY_FILE), self.read(UAV_MAC_FILE)
        if own is not None:
            return {self.enclave: own}
        return {u: bytes.fromhex(k) for u, k in json.loads(table).items()} if table else {}

    def tag_keys(self) -> dict:
        """peer id -> pair key of per-UAV tags (tags.py): a broadcaster's one per UAV, a UAV's
        one per broadcaster; none in a keystore made before tags (then the signature decides)."""
        table = self.read(TAG_KEY_FILE)
        return {p: bytes.fromhex(k) for p, k in json.loads(table).items()} if table else {}

    def policy(self) -> Policy:
        return Policy.load(os.path.join(self.path, "policy.json"))

    def read(self, name: str) -> Optional[bytes]:
        """An enrolment file of this enclave, None if absent."""
        p = os.path.join(self.enclave_dir, name)
        if not os.path.exists(p):
            return None
        with open(p, "rb") as fh:
            return fh.read()
