"""Sealed service replies, and clients that follow no other (issue 14).

A second server on a service name cannot be stopped at this level, and in rclpy the first reply
to a request completes its future (a later one is dropped), so the fastest server would win;
and a client that matched the second server before the policy's sends its request to that one
only. So a server seals every reply, bound to its request (`serving`), and a client's call
completes only with a reply that its policy's server sealed for that request
(`sealed_replies`): any other is refused and counted with its reason (unsigned, not_permitted,
bad_signature, ...), the call stays pending for the server's own reply, and the request goes out
once more, sealed anew (RESENDS times per call at most), in case the server never got it. The
server answers a request whose fields it has accepted before with that first answer, so a
request sent again has no second effect (no second registration of one UAV, no second task of
one id). Unsecured (no keystore) both are as rclpy's.

    node.create_service(RegisterUav, name, serving(node.secure, name, node._on_register), ...)
    client = sealed_replies(node.secure, node.create_client(RegisterUav, name, ...), name)
"""
from __future__ import annotations

import collections
import inspect
import threading
import time
import weakref

from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.security.framing import SEAL_FIELD

RESENDS = 3           # a request sent again after refused replies, per call
HELD_ANSWERS = 4096   # accepted answers a server keeps for requests sent again (the oldest go first)
HELD_S = 60.0         # ... and for at most this long: a request is sent again within its call's
                      # seconds, and a long run's every answer kept grew the orchestrator (issue 29)


def serving(secure, name: str, callback):
    """`callback` (req, res) -> res, sync or a coroutine, as a service callback whose every reply
    is sealed by this node for its request, and whose accepted answers are given again to a
    request of the same fields."""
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
        self._held: collections.OrderedDict = collections.OrderedDict()   # key -> (monotonic s, answer)
        self._lock = threading.Lock()   # a reentrant callback group may answer in threads
        self.clock = time.monotonic

    @staticmethod
    def _key(req) -> tuple:
        return req.seal.signer, request_digest(req)

    def again(self, req, res):
        """res holding the answer given before to a request of these fields (admitted first, as
        any request: a replay of that one is refused), or None when there is none."""
        with self._lock:
            self._forget(self.clock())
            held = self._held.get(self._key(req))
        if held is None:
            return None
        held = held[1]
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
                now = self.clock()
                key = self._key(req)
                self._held.pop(key, None)   # to the end: the order is the order of answering
                self._held[key] = (now, res)
                self._forget(now)
        return self.secure.seal_reply(self.name, res, req)

    def _forget(self, now: float) -> None:
        """Drop the answers past HELD_S, and the oldest past HELD_ANSWERS (under the lock)."""
        while self._held and (len(self._held) > HELD_ANSWERS or now - next(iter(self._held.values()))[0] > HELD_S):
            self._held.popitem(last=False)


class _Call:
    """One call_async: its future (what the caller holds), its request, the re-sends left.
    The future only weakly: a _Call is the value of a WeakKeyDictionary keyed by that future,
    and a value holding its key keeps the entry for good (a long run's every call, issue 29)."""

    def __init__(self, future, req):
        self._future, self.req, self.left, self.sent = weakref.ref(future), req, RESENDS, []   # sent: weakrefs

    @property
    def future(self):
        """The call's future, None once nobody holds it."""
        return self._future()


def sealed_replies(secure, client, name: str):
    """client, each call completed only by a reply SecureNode.admit_reply admits for its request.
    rclpy's executor hands a reply to `client.get_pending_request(seq)`'s future (`set_result`):
    here that future is behind a gate that passes only an admitted reply."""
    if not secure.enabled:
        return client
    calls = weakref.WeakKeyDictionary()   # pending future (the call's or a re-send's) -> its _Call
    call_async, pending = client.call_async, client.get_pending_request

    def call(req):
        future = call_async(req)
        calls[future] = _Call(future, req)
        future.add_done_callback(lambda _: [client.remove_pending_request(f) for f in
                                            (r() for r in calls[future].sent) if f is not None])
        return future

    def refused(c: _Call) -> None:
        if c.left <= 0 or c.future is None or c.future.done():
            return
        c.left -= 1
        again = call_async(secure.seal(name, c.req))   # the same fields, sealed anew
        calls[again] = c
        c.sent.append(weakref.ref(again))   # weakly too: `again` is a key of `calls` as well
        again.add_done_callback(lambda f: c.future is None or c.future.done() or c.future.set_result(f.result()))

    def gated(sequence: int):
        future = pending(sequence)   # KeyError: no request of that sequence is pending
        c = calls.get(future)
        if c is None:
            return future
        return _Gate(future, lambda res: secure.admit_reply(name, res, c.req), lambda: refused(c))

    client.call_async, client.get_pending_request = call, gated
    return client


class _Gate:
    """A pending future as the executor sees it: a reply reaches it only when `admit(reply)`."""

    def __init__(self, future, admit, on_refused):
        self._future, self._admit, self._on_refused = future, admit, on_refused

    def set_result(self, response) -> None:
        if self._admit(response):
            self._future.set_result(response)
        else:   # refused and counted: the call waits for the server's reply, and asks again
            self._on_refused()

    def __getattr__(self, attr):   # everything else (the executor's _set_executor) is the future's
        return getattr(self._future, attr)
