"""A minimal Foxglove WebSocket client (standard library only) for bubbly's live-view server.

Speaks the `foxglove.sdk.v1` subprotocol of the foxglove 0.30 crate (inline schemas in
`advertise`): records serverInfo and the advertised channels, subscribes to one topic and
receives binary message-data frames (opcode 0x01, u32 LE subscription id, u64 LE log time,
payload).

Usage: foxglove_peer.py --port 8765 --topic /bubbly/metrics --messages 2 --seconds 10
                        --out RESULT.json
"""
import argparse
import base64
import hashlib
import json
import os
import socket
import struct
import sys
import time

SUBPROTOCOL = "foxglove.sdk.v1"
WS_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

OP_CONT, OP_TEXT, OP_BINARY, OP_CLOSE, OP_PING, OP_PONG = 0x0, 0x1, 0x2, 0x8, 0x9, 0xA


class Closed(Exception):
    pass


class WebSocket:
    """RFC 6455 client over a plain TCP socket: masked client frames, unmasked server frames."""

    def __init__(self, sock):
        self.sock = sock
        self.buf = b""

    @classmethod
    def connect(cls, host, port, path="/", timeout=2.0):
        sock = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET {path} HTTP/1.1\r\n"
            f"Host: {host}:{port}\r\n"
            "Upgrade: websocket\r\n"
            "Connection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\n"
            "Sec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n"
            "\r\n"
        )
        sock.sendall(request.encode())
        ws = cls(sock)
        while b"\r\n\r\n" not in ws.buf:
            ws._fill()
        head, ws.buf = ws.buf.split(b"\r\n\r\n", 1)
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0] + " ":
            raise ConnectionError(f"handshake refused: {lines[0]!r}")
        headers = {}
        for line in lines[1:]:
            name, _, value = line.partition(":")
            headers[name.strip().lower()] = value.strip()
        accept = base64.b64encode(hashlib.sha1((key + WS_GUID).encode()).digest()).decode()
        if headers.get("sec-websocket-accept") != accept:
            raise ConnectionError("bad Sec-WebSocket-Accept")
        if headers.get("sec-websocket-protocol") != SUBPROTOCOL:
            raise ConnectionError(
                f"subprotocol not negotiated: {headers.get('sec-websocket-protocol')!r}"
            )
        return ws

    def _fill(self):
        chunk = self.sock.recv(65536)
        if not chunk:
            raise Closed("connection closed by server")
        self.buf += chunk

    def _take(self, n):
        while len(self.buf) < n:
            self._fill()
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def send(self, opcode, payload=b""):
        if isinstance(payload, str):
            payload = payload.encode()
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack("!Q", n)
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i & 3] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + masked)

    def _frame(self):
        b0, b1 = self._take(2)
        fin, opcode = bool(b0 & 0x80), b0 & 0x0F
        n = b1 & 0x7F
        if n == 126:
            (n,) = struct.unpack("!H", self._take(2))
        elif n == 127:
            (n,) = struct.unpack("!Q", self._take(8))
        mask = self._take(4) if b1 & 0x80 else None
        payload = self._take(n)
        if mask:  # servers must not mask, but tolerate it
            payload = bytes(b ^ mask[i & 3] for i, b in enumerate(payload))
        return fin, opcode, payload

    def recv(self):
        """Returns (opcode, payload) of the next complete text/binary message."""
        parts, first = [], None
        while True:
            fin, opcode, payload = self._frame()
            if opcode == OP_PING:
                self.send(OP_PONG, payload)
                continue
            if opcode == OP_PONG:
                continue
            if opcode == OP_CLOSE:
                try:
                    self.send(OP_CLOSE, payload[:2])
                except OSError:
                    pass
                code = struct.unpack("!H", payload[:2])[0] if len(payload) >= 2 else None
                raise Closed(f"server closed (code {code})")
            if opcode in (OP_TEXT, OP_BINARY):
                first, parts = opcode, [payload]
            elif opcode == OP_CONT and first is not None:
                parts.append(payload)
            else:
                raise ConnectionError(f"unexpected opcode {opcode:#x}")
            if fin:
                return first, b"".join(parts)

    def close(self):
        try:
            self.send(OP_CLOSE, struct.pack("!H", 1000))
        except OSError:
            pass
        self.sock.close()


def connect_retrying(host, port, deadline):
    last = None
    while time.monotonic() < deadline:
        try:
            return WebSocket.connect(host, port)
        except (OSError, ConnectionError) as e:
            last = e
            time.sleep(0.1)
    raise TimeoutError(f"no Foxglove server at {host}:{port}: {last}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=8765)
    ap.add_argument("--topic", required=True)
    ap.add_argument("--messages", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    deadline = time.monotonic() + args.seconds
    result = {"server": None, "channels": [], "messages": [], "errors": []}
    channels = {}  # channel id -> record
    subscription_id = 1
    subscribed_channel = None
    ws = None
    try:
        ws = connect_retrying(args.host, args.port, deadline)
        while len(result["messages"]) < args.messages:
            left = deadline - time.monotonic()
            if left <= 0:
                result["errors"].append("timed out")
                break
            ws.sock.settimeout(left)
            opcode, payload = ws.recv()
            if opcode == OP_TEXT:
                msg = json.loads(payload)
                op = msg.get("op")
                if op == "serverInfo":
                    result["server"] = msg.get("name")
                    result["capabilities"] = msg.get("capabilities", [])
                elif op == "advertise":
                    for ch in msg.get("channels", []):
                        schema = ch.get("schema", "")
                        rec = {
                            "id": ch.get("id"),
                            "topic": ch.get("topic"),
                            "encoding": ch.get("encoding"),
                            "schemaName": ch.get("schemaName"),
                            "schemaEncoding": ch.get("schemaEncoding"),
                            "schemaHasHeader": "MSG: std_msgs/Header" in schema,
                            "schemaLength": len(schema),
                        }
                        channels[rec["id"]] = rec
                        result["channels"].append(rec)
                        if subscribed_channel is None and rec["topic"] == args.topic:
                            subscribed_channel = rec["id"]
                            ws.send(OP_TEXT, json.dumps({
                                "op": "subscribe",
                                "subscriptions": [
                                    {"id": subscription_id, "channelId": subscribed_channel}
                                ],
                            }))
                            result["subscribed"] = {
                                "subscriptionId": subscription_id,
                                "channelId": subscribed_channel,
                            }
                elif op == "unadvertise":
                    ids = msg.get("channelIds", [])
                    if subscribed_channel in ids:
                        result["errors"].append(f"channel {subscribed_channel} unadvertised")
                elif op == "status":
                    result["errors"].append(f"status: {msg.get('message')}")
            elif opcode == OP_BINARY and payload:
                if payload[0] != 0x01 or len(payload) < 13:
                    continue  # time, service responses, ...
                sub_id, log_time = struct.unpack_from("<IQ", payload, 1)
                if sub_id != subscription_id:
                    continue
                data = payload[13:]
                result["messages"].append({
                    "subscriptionId": sub_id,
                    "logTime": log_time,
                    "length": len(data),
                    "head": data[:4].hex(),
                })
    except (OSError, ConnectionError, TimeoutError, Closed, ValueError) as e:
        result["errors"].append(f"{type(e).__name__}: {e}")
    finally:
        if ws is not None:
            ws.close()

    if subscribed_channel is None:
        result["errors"].append(f"topic {args.topic} not advertised")
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    ok = len(result["messages"]) >= args.messages
    print(
        f"foxglove_peer: server={result['server']!r} channels={len(result['channels'])} "
        f"messages={len(result['messages'])}/{args.messages}"
        + ("" if ok else f" errors={result['errors']}"),
        file=sys.stderr,
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
