"""Sealed service replies, and clients that follow no other (issue 14).

A second server on a service name cannot be stopped at this level, and in rclpy the first reply
to a request completes its future (a later one is dropped), so the fastest server would win.
So a server seals every reply, bound to its request (`serving`), and a client's futures complete
only with a reply that its policy's server sealed for that request (`sealed_replies`): any other
is refused and counted with its reason (unsigned, not_permitted, bad_signature, ...), and the
request stays pending for the server's own reply. Unsecured (no keystore) both are as rclpy's.

    node.create_service(RegisterUav, name, serving(node.secure, name, node._on_register), ...)
    client = sealed_replies(node.secure, node.create_client(RegisterUav, name, ...), name)
"""
from __future__ import annotations

import inspect
import weakref


def serving(secure, name: str, callback):
    """`callback` (req, res) -> res, sync or a coroutine, as a service callback whose every reply
    is sealed by this node for its request."""
    if not secure.enabled:
        return callback
    if inspect.iscoroutinefunction(callback):
        async def answer(req, res):
            return secure.seal_reply(name, await callback(req, res), req)
    else:
        def answer(req, res):
            return secure.seal_reply(name, callback(req, res), req)
    return answer


def sealed_replies(secure, client, name: str):
    """client, its futures completed only by a reply SecureNode.admit_reply admits for their
    request. rclpy's executor hands a reply to `client.get_pending_request(seq)`'s future
    (`set_result`): here that future is behind a gate that passes only an admitted reply."""
    if not secure.enabled:
        return client
    requests = weakref.WeakKeyDictionary()   # pending future -> its request (a reply's bound)
    call_async, pending = client.call_async, client.get_pending_request

    def call(req):
        future = call_async(req)
        requests[future] = req
        return future

    def gated(sequence: int):
        future = pending(sequence)   # KeyError: no request of that sequence is pending
        return _Gate(future, lambda res: future in requests and secure.admit_reply(name, res, requests[future]))

    client.call_async, client.get_pending_request = call, gated
    return client


class _Gate:
    """A pending future as the executor sees it: a reply reaches it only when `admit(reply)`."""

    def __init__(self, future, admit):
        self._future, self._admit = future, admit

    def set_result(self, response) -> None:
        if self._admit(response):   # else refused and counted: the request waits for the next reply
            self._future.set_result(response)

    def __getattr__(self, attr):   # everything else (the executor's _set_executor) is the future's
        return getattr(self._future, attr)
