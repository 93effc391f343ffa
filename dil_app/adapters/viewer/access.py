"""Who may drive through the browser view: this machine always, other machines only with the token.

The viewer accepts driving keys, pedal buttons, resets, pause, controller switches, gains
and ratings. Bound to loopback (the default ``--host 127.0.0.1``) only this machine can
reach it. Bound elsewhere (``--host 0.0.0.0``), :func:`network_warning` is printed and a
random token (:func:`new_token`) is put in the printed URL; a client that is not on loopback
must present it, or it only watches.

How the token reaches the server: viser's page opens its websocket to the URL given in its
own ``?websocket=`` parameter, so the printed URL is
``http://HOST:PORT/?websocket=ws://HOST:PORT/?token=TOKEN`` and the token arrives in the
websocket handshake's request path, with the connection it authorises (the page's address
alone is never sent over the websocket). The server reads each connection's peer address
and request path when the client connects (:meth:`ClientAccess.admit`).

What is protected: every control the viewer binds (driving, shifting, reset, pause,
controller, gains, rating sliders and submit): from a client without the token its events
are dropped, a slider it moved is set back, and it is told it only watches. What is not:
viewing (the scene, dashboard and plots go to every client that reaches the port, and the
camera choice is each client's own); the token travels in clear text over plain HTTP and
websocket (anyone who can read the network traffic can copy it); a proxy or tunnel on this
machine (``ssh -L``, a local reverse proxy) makes its clients loopback.
"""

from __future__ import annotations

import ipaddress
import secrets
import socket
from urllib.parse import parse_qs, quote, urlsplit

TOKEN_BYTES = 16  # [bytes] of randomness in a token (22 URL-safe characters)


def is_loopback(address: str | None) -> bool:
    """True for a loopback IP address (127.0.0.0/8, ::1, IPv4-mapped 127.x) or ``localhost``."""
    if not address:
        return False
    if address == "localhost":
        return True
    try:
        ip = ipaddress.ip_address(address.split("%", 1)[0])
    except ValueError:
        return False
    mapped = getattr(ip, "ipv4_mapped", None)
    return bool(ip.is_loopback or (mapped is not None and mapped.is_loopback))


def is_loopback_host(host: str) -> bool:
    """True if a server bound to ``host`` is reachable from this machine only."""
    if is_loopback(host):
        return True
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except OSError:
        return False
    return bool(infos) and all(is_loopback(str(info[4][0])) for info in infos)


def new_token() -> str:
    """A fresh random token (``secrets.token_urlsafe``)."""
    return secrets.token_urlsafe(TOKEN_BYTES)


def network_warning(host: str, port: int) -> str:
    """The one line printed when the viewer listens beyond this machine."""
    return (f"viewer on {host}:{port} accepts driving input from the network; "
            f"clients need the token in the URL")


def viewer_url(host: str, port: int, token: str | None) -> str:
    """The URL to open: plain on loopback, with the token in the websocket address otherwise.

    An unspecified bind address (``0.0.0.0``, ``::``) is shown as this machine's host name.
    """
    if token is not None and host in ("0.0.0.0", "::", ""):
        host = socket.gethostname()
    shown = f"[{host}]" if ":" in host else host
    base = f"http://{shown}:{port}"
    if token is None:
        return base
    return f"{base}/?websocket=ws://{shown}:{port}/?token={quote(token, safe='')}"


def token_in(path: str | None) -> str | None:
    """The ``token`` query parameter of a request path (``/?token=...``), or None."""
    if not path:
        return None
    values = parse_qs(urlsplit(path).query).get("token")
    return values[0] if values else None


class ClientAccess:
    """Each connected client's right to control: loopback, or the token in its websocket path.

    Args:
        token: The token non-loopback clients must present; None: only loopback clients control.
    """

    def __init__(self, token: str | None) -> None:
        self.token = token
        self._allowed: dict[int, bool] = {}

    def admit(self, client_id: int, address: str | None, path: str | None) -> bool:
        """Decide once, when the client connects, whether it may control; returns the decision.

        Args:
            client_id: viser's id of the client.
            address: The peer's IP address (None when unknown: treated as not loopback).
            path: The websocket handshake's request path (where the token is).
        """
        got = token_in(path)
        ok = is_loopback(address) or (self.token is not None and got is not None
                                      and secrets.compare_digest(got, self.token))
        self._allowed[client_id] = ok
        return ok

    def known(self, client_id: int) -> bool:
        """Whether the client was admitted (or refused) already."""
        return client_id in self._allowed

    def allowed(self, client_id: int) -> bool:
        """Whether a connected client may control (False for one never admitted)."""
        return self._allowed.get(client_id, False)

    def forget(self, client_id: int) -> None:
        """The client disconnected."""
        self._allowed.pop(client_id, None)


__all__ = ["ClientAccess", "is_loopback", "is_loopback_host", "network_warning", "new_token", "token_in",
           "viewer_url"]
