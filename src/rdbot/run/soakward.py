"""The people around the soak's real-time stack: nurse, patients, dashboards that drop, all over the real API.

They use the brain as people do, through its HTTP API and its WebSocket (`/ws`), and never see
inside it: `Ward` is the nurse who keeps the robot busy (orders to seeded rooms, "Loaded" once
the ward's hands have put the tray on, a cancel when the robot holds an order) and the patients,
who log in with their room's PIN, read the code on their dashboard and type it on the virtual
keypad; `Dashboards` are staff screens left open that the soak drops without a close frame and
that log in again and reconnect. Reaction times come from `rdbot.run.actors.Delays` (the
simulated hospital's), drawn from a seeded generator. A brain that restarts forgets sessions:
everyone logs in again on a 401, and retries while it is down.
"""

from __future__ import annotations

import contextlib
import http.client
import json
import random
import re
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

from websockets.exceptions import WebSocketException
from websockets.sync.client import ClientConnection, connect

from rdbot.run.actors import Delays
from rdbot.run.apicall import api_call
from rdbot.sites import Site

STAFF = {"user": "infirmier", "pass": "soins123"}
# the brain is down or restarting (a kill -9 mid-answer is an IncompleteRead), or the line is
DOWN = (OSError, http.client.HTTPException, WebSocketException, TimeoutError, ValueError)
BUSY = 2  # open orders (current and queued) the nurse keeps


class Api:
    """One person's HTTP calls to the brain, logging in again when a restarted brain forgot them."""

    def __init__(self, url: str, login: Callable[[Api], str]) -> None:
        self.url = url
        self._login = login
        self.token: str | None = None

    def call(self, method: str, path: str, *, token: str | None = None, form: dict[str, str] | None = None,
             body: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        """One request; the status and the JSON answer (4xx/5xx returned, not raised); OSError while down."""
        return api_call(self.url, method, path, token, form=form, body=body, timeout=10)

    def session(self) -> str:
        """A valid token (logging in if needed)."""
        if self.token is None:
            self.token = self._login(self)
        return self.token

    def as_me(self, method: str, path: str, **kw: Any) -> tuple[int, dict[str, Any]]:
        """A call with my session; logs in again once on a 401."""
        status, answer = self.call(method, path, token=self.session(), **kw)
        if status == 401:
            self.token = None
            status, answer = self.call(method, path, token=self.session(), **kw)
        return status, answer

    def socket(self) -> ClientConnection:
        """A dashboard socket with my session (greeted, or OSError/WebSocketException)."""
        ws_url = self.url.replace("http", "ws", 1) + f"/ws?token={self.session()}"
        ws = connect(ws_url, open_timeout=10, close_timeout=1)
        first = json.loads(ws.recv(timeout=10))
        if first.get("action") != "hello":
            ws.close()
            self.token = None
            raise ConnectionError(f"the socket said {first.get('action')}: {first.get('data')}")
        return ws


def staff_login(api: Api) -> str:
    status, answer = api.call("POST", "/auth?role=staff", form=STAFF)
    if status != 200:
        raise ConnectionError(f"staff log-in refused: {status} {answer}")
    return str(answer["token"])


def _patient_login(room: str, pin: str) -> Callable[[Api], str]:
    def login(api: Api) -> str:
        status, answer = api.call("POST", "/auth?role=patient", form={"room": room, "pin": pin})
        if status != 200:
            raise ConnectionError(f"patient log-in for {room} refused: {status} {answer}")
        return str(answer["token"])

    return login


class Ward(threading.Thread):
    """The nurse and the patients, in their own thread until `stop()`.

    `draining` ends the shift: no new orders, the queued ones are cancelled, the current one is
    still delivered (or held and cancelled), so the soak ends within one delivery.
    """

    def __init__(self, url: str, site: Site, rooms: Iterator[str], seed: int,
                 log: Callable[[str], None]) -> None:
        super().__init__(name="soak-ward", daemon=True)
        self._rooms = rooms
        self._rng = random.Random(f"ward-{seed}")
        self._delays = Delays()
        self._log = log
        self._nurse = Api(url, staff_login)
        self._patients = {name: Api(url, _patient_login(name, room.pin)) for name, room in site.rooms.items()}
        self._number = 1  # of the next order; used up only once the brain has answered
        self._lock = threading.Lock()  # the flood's nurse orders from another thread
        self._done: dict[tuple[str, str], float] = {}  # (what, order id) -> when it may be done again
        self._stopping = threading.Event()
        self.draining = False
        self.placed: list[str] = []  # ids the brain accepted
        self.refused = 0  # orders it refused (queue full)
        self.typed = 0  # codes typed to the end
        self.last: dict[str, Any] = {}  # the last /status seen
        self.last_at = float("-inf")  # when (time.monotonic())

    def stop(self) -> None:
        """Stop acting after the current step."""
        self._stopping.set()
        self.join(timeout=30)

    def run(self) -> None:
        while not self._stopping.wait(0.5):
            try:
                self._step()
            except DOWN:
                self._stopping.wait(1.0)
            except Exception as exc:  # noqa: BLE001 - an answer not as documented: say so, carry on
                self._log(f"the ward could not act on the brain's answer: {exc!r}")

    def _step(self) -> None:
        status, answer = self._nurse.as_me("GET", "/status")
        if status != 200:
            return
        self.last, self.last_at = answer, time.monotonic()
        state, order = answer.get("state"), answer.get("order") or {}
        open_orders = (1 if order else 0) + len(answer.get("queue") or ())
        if not self.draining and open_orders < BUSY:
            self.order(next(self._rooms))
        if self.draining:  # the shift ends: what waits is cancelled, the current delivery goes on
            for queued in answer.get("queue") or ():
                if self._due("cancel", queued, 20.0):
                    self._nurse.as_me("DELETE", f"/orders/{queued['id']}")
        if state == "WAITING_LOADING" and answer.get("button") == 1 and self._due("loaded", order, 20.0):
            self._wait(self._delays.confirm_loaded)
            self._send(self._nurse, {"action": "kitchen_loaded"}, {"ack", "error"})
        elif state == "WAITING_DELIVERY" and order and self._due("typed", order, 30.0):
            self._type(order)
        elif state == "HELD" and order and self._due("cancel", order, 20.0):
            self._log(f"the robot holds order {order['id']}: the nurse cancels it")
            self._nurse.as_me("DELETE", f"/orders/{order['id']}")

    def order(self, room: str, nurse: Api | None = None) -> bool:
        """Order a delivery to `room`; whether the brain accepted it (False: refused, e.g. queue full)."""
        with self._lock:
            order_id = f"soak-{self._number:04d}"
            body = {"room": room, "id": order_id}
            status, answer = (nurse or self._nurse).as_me("POST", "/orders", body=body)
            self._number += 1
            if status == 201:
                self.placed.append(order_id)
            else:
                self.refused += 1
        if status != 201 and nurse is None:
            self._log(f"order {order_id} to {room} refused: {status} {answer.get('msg', answer)}")
        return status == 201

    def _due(self, what: str, order: dict[str, Any], again_s: float) -> bool:
        key, now = (what, str(order.get("id"))), time.monotonic()
        if self._done.get(key, 0.0) > now:
            return False
        self._done[key] = now + again_s
        return True

    def _wait(self, bounds: tuple[float, float]) -> None:
        self._stopping.wait(self._rng.uniform(*bounds))

    def _type(self, order: dict[str, Any]) -> None:
        """The patient reads the code on their dashboard and types it: `#`, the digits, `*`."""
        patient = self._patients[str(order["room"])]
        self._wait(self._delays.start_typing)
        status, answer = patient.as_me("GET", "/orders")
        mine = {o["id"]: o for o in answer.get("orders", ())} if status == 200 else {}
        code = mine.get(order["id"], {}).get("code")
        if not code:
            return
        keys = ["#", *code, "*"]  # clear first: a socket lost mid-code leaves digits typed
        with contextlib.closing(patient.socket()) as ws:
            for key in keys:
                ws.send(json.dumps({"action": "keypad", "key": key}))
                self._wait(self._delays.between_keys)
            if _next(ws, {"delivery_confirmed"}, 20.0) is not None:
                self.typed += 1

    def _send(self, who: Api, frame: dict[str, Any], answers: set[str]) -> dict[str, Any] | None:
        with contextlib.closing(who.socket()) as ws:
            ws.send(json.dumps(frame))
            return _next(ws, answers, 10.0)


def _next(ws: ClientConnection, actions: set[str], seconds: float) -> dict[str, Any] | None:
    """The next message with one of `actions` within `seconds`, or None."""
    deadline = time.monotonic() + seconds
    while (left := deadline - time.monotonic()) > 0:
        try:
            message = json.loads(ws.recv(timeout=left))
        except TimeoutError:
            return None
        if message.get("action") in actions:
            return message
    return None


class Dashboards:
    """`count` staff dashboards kept open, each in a thread; `drop(k, away_s)` cuts k of them off.

    `drops` holds (seconds into the soak of the reconnect's start, seconds until greeted again)
    for each dropped one (None while not yet greeted); `refused` counts why attempts failed (the
    exception's type and, for an HTTP refusal, its status), so a slow reconnect can be explained.
    """

    def __init__(self, url: str, count: int, clock: Callable[[], float]) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self._sockets: dict[int, ClientConnection] = {}
        self._away_until: dict[int, float] = {}
        self._pending: dict[int, int] = {}  # dashboard -> its index in `drops`
        self._stopping = threading.Event()
        self.drops: list[tuple[float, float | None]] = []
        self.refused: Counter[str] = Counter()
        self._threads = [threading.Thread(target=self._run, args=(i, Api(url, staff_login)), daemon=True,
                                          name=f"soak-dashboard-{i}") for i in range(count)]
        for thread in self._threads:
            thread.start()

    def drop(self, count: int, away_s: float) -> int:
        """Cut `count` connected dashboards off (no close frame); they reconnect after `away_s`."""
        with self._lock:
            chosen = sorted(self._sockets)[:count]
            for i in chosen:
                self._away_until[i] = self._clock() + away_s
                with contextlib.suppress(OSError):
                    self._sockets[i].socket.shutdown(socket.SHUT_RDWR)
        return len(chosen)

    def close(self) -> None:
        """Close every dashboard."""
        self._stopping.set()
        with self._lock:
            for ws in self._sockets.values():
                with contextlib.suppress(OSError):
                    ws.socket.shutdown(socket.SHUT_RDWR)
        for thread in self._threads:
            thread.join(timeout=15)

    def _run(self, i: int, api: Api) -> None:
        while not self._stopping.is_set():
            with self._lock:
                away = self._away_until.pop(i, None)
            if away is not None:
                self._stopping.wait(max(0.0, away - self._clock()))
                with self._lock:
                    self._pending[i] = len(self.drops)
                    self.drops.append((self._clock(), None))
            try:
                ws = api.socket()
            except DOWN as exc:
                with self._lock:
                    self.refused[_reason(exc)] += 1
                self._stopping.wait(0.5)
                continue
            with self._lock:
                self._sockets[i] = ws
                if i in self._pending:
                    start, _ = self.drops[self._pending[i]]
                    self.drops[self._pending.pop(i)] = (start, self._clock() - start)
            with contextlib.suppress(*DOWN):
                while not self._stopping.is_set():
                    _drain(ws)
            with self._lock:
                self._sockets.pop(i, None)
            with contextlib.suppress(*DOWN):
                ws.close()


def _reason(exc: BaseException) -> str:
    """An attempt's failure in a word or two: the exception's type, and a refused log-in's status."""
    status = re.match(r".*log-in refused: (\d{3})", str(exc))
    return type(exc).__name__ + (f" {status[1]}" if status else "")


def _drain(ws: ClientConnection) -> None:
    """Read what the dashboard is sent (a second's worth), as a browser does."""
    with contextlib.suppress(TimeoutError):
        ws.recv(timeout=1.0)
