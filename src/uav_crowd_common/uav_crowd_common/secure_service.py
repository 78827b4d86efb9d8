"""Sealed service replies, and one answer per request however often it comes (issue 14).

A second server on a service name cannot be stopped at this level: in rclpy the first reply to a
request wins and the second is dropped. So a server seals every reply, bound to its request
(`serving`); a client follows only a reply the policy's server sealed (SecureNode.admit_reply:
a refused one is counted with its reason) and sends the request again, sealed anew, when it got
another (`Retries`: RETRIES times, then it fails saying why). The server answers a request whose
fields it has accepted before (the retry: the same fields under a later seal) with that first
answer, so a retry has no second effect (no second registration of one UAV, no second task of
one id). Unsecured (no keystore) a server's callback runs as it is.

    node.create_service(RegisterUav, name, serving(node.secure, name, node._on_register), ...)
"""
from __future__ import annotations

import collections
import inspect
import threading

from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.security.framing import SEAL_FIELD

RETRIES = 10          # requests sent again after a refused reply, per call
HELD_ANSWERS = 4096   # accepted answers a server keeps for retries (the oldest go first)


def serving(secure, name: str, callback):
    """`callback` (req, res) -> res, sync or a coroutine, as a service callback whose every reply
    is sealed by this node and whose accepted answers are given again to a retried request."""
    if not secure.enabled:
        return callback
    answers = _Answers(secure, name)
    if inspect.iscoroutinefunction(callback):
        async def answer(req, res):
            again = answers.again(req, res)
            return answers.sealed(req, again if again is not None else await callback(req, res))
    else:
        def answer(req, res):
            again = answers.again(req, res)
            return answers.sealed(req, again if again is not None else callback(req, res))
    return answer


class _Answers:
    """A server's accepted answers, by the request's signer and fields (its seal left out)."""

    def __init__(self, secure, name: str):
        self.secure, self.name = secure, name
        self._held: collections.OrderedDict = collections.OrderedDict()
        self._lock = threading.Lock()   # a reentrant callback group may answer in threads

    @staticmethod
    def _key(req) -> tuple:
        return req.seal.signer, request_digest(req)

    def again(self, req, res):
        """res holding the answer given before to a request of these fields (admitted first, as
        any request: a replay of the first is refused), or None when there is none."""
        with self._lock:
            held = self._held.get(self._key(req))
        if held is None:
            return None
        why = self.secure.request_refused(self.name, req)
        if why:
            res.accepted, res.message = False, why
            return res
        for field in type(res).get_fields_and_field_types():
            if field != SEAL_FIELD:
                setattr(res, field, getattr(held, field))
        return res

    def sealed(self, req, res):
        if getattr(res, "accepted", False):
            with self._lock:
                self._held[self._key(req)] = res
                while len(self._held) > HELD_ANSWERS:
                    self._held.popitem(last=False)
        return self.secure.seal_reply(self.name, res, req)


class Retries:
    """A client's count of the requests it sent again after a refused reply, per call."""

    def __init__(self, limit: int = None):
        self.limit, self.sent_again = RETRIES if limit is None else limit, 0

    def again(self) -> bool:
        """True when the request may be sent once more (counted); False: give up."""
        if self.sent_again >= self.limit:
            return False
        self.sent_again += 1
        return True

    def gave_up(self, name: str) -> str:
        return (f"no reply to {name} sealed by its server in {self.sent_again + 1} tries "
                "(another node answers it: see the refused replies)")

