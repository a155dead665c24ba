#!/usr/bin/env python3
"""The attacks of docs/hardening.md against the real server binary, one fresh server each.

    scripts/attack-test.py BINARY [ROW ...]      (scripts/attack-test.sh builds and runs it)

For each attack a second client probes the server every 0.25 s with `GET /health` and a small
uncached `POST /impact` (new connection each time). The script prints one table row per
attack: the server's CPU seconds in the 2 s after the attacking client is gone (or has got its
answer), its peak resident memory (VmHWM), its resident memory 3 s after the attack, and the
probes' worst latencies. It fails (exit 1) when an attack's own check fails, the CPU after the
client is gone is 0.1 s or more, the peak RSS is over the documented bound, a `/health` probe
took 50 ms or more, or a small `/impact` probe took 250 ms or more (or failed).

Needs `requests`, `httpx` and `h2` (scripts/attack-test.sh installs them in a venv).
"""

import http.client
import json
import multiprocessing
import queue
import os
import socket
import statistics
import subprocess
import sys
import threading
import time
import urllib.request

BIN = sys.argv[1]
ONLY = set(sys.argv[2:])
CLK_TCK = os.sysconf("SC_CLK_TCK")
MIB = 1024 * 1024
# The server's settings for every attack: a 64 MiB cache, a 128 MiB answer memory budget.
BASE_ENV = {
    "HEAD_IMPACT_CACHE__MAX_BYTES": str(64 * MIB),
    "HEAD_IMPACT_SERVER__ANSWER_MEMORY_BYTES": str(128 * MIB),
    "HEAD_IMPACT_LOG__LEVEL": "warn",
}
# Documented bound of the peak RSS: cache + answer memory + 96 MiB (code, threads, buffers).
RSS_BOUND = (64 + 128 + 96) * MIB
CPU_AFTER_BOUND = 0.1
HEALTH_BOUND = 0.050
IMPACT_BOUND = 0.250

SCENARIO = {
    "head": {"radius": 0.08, "thickness": 0.007, "density": 1900,
             "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 0.0},
    "impactor": {"radius": 0.08, "thickness": 0.007, "density": 1900,
                 "youngs_modulus": 6.5e9, "poisson_ratio": 0.22, "velocity": 3.0},
    "contact": {"radius": 0.012, "e0": 5.025e9, "e_inf": 5.69e9, "gamma": 0.6,
                "tau_eps": 1e-6},
}


def scenario(e0_scale=1.0, samples=None, **extra):
    body = json.loads(json.dumps(SCENARIO))
    body["contact"]["e0"] *= e0_scale
    if samples:
        body["output"] = {"samples": samples}
    body.update(extra)
    return body


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Client:
    """Requests to the server on `port`, each on a new connection."""

    def __init__(self, port):
        self.port = port

    def get(self, path, timeout=10, headers=None):
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            c.request("GET", path, headers=headers or {})
            r = c.getresponse()
            return r.status, dict(r.getheaders()), r.read()
        finally:
            c.close()

    def post(self, path, body, timeout=30, headers=None):
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            c.request("POST", path, body=data,
                      headers={"content-type": "application/json", **(headers or {})})
            r = c.getresponse()
            return r.status, dict(r.getheaders()), r.read()
        finally:
            c.close()

    def metric(self, name):
        _, _, text = self.get("/metrics")
        for line in text.decode().splitlines():
            if line.startswith(name + " "):
                return float(line.split()[1])
        return None


class Server(Client):
    """The binary, serving on a free port with BASE_ENV and `env`."""

    def __init__(self, env):
        super().__init__(free_port())
        full = dict(os.environ, **BASE_ENV, **env,
                    HEAD_IMPACT_SERVER__BIND=f"127.0.0.1:{self.port}")
        self.proc = subprocess.Popen([BIN, "serve"], env=full, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        deadline = time.time() + 10
        while True:
            try:
                self.get("/health", timeout=1)
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.05)

    def cpu(self):
        fields = open(f"/proc/{self.proc.pid}/stat").read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLK_TCK

    def status(self, key):
        for line in open(f"/proc/{self.proc.pid}/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
        raise KeyError(key)

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def probe_loop(port, running, done, results):
    """GET /health and a small uncached POST /impact every 0.25 s, each on a new connection,
    in a process of its own (the attacking clients' parsing would hold this one's GIL)."""
    server = Client(port)
    n = 0
    while not done.is_set():
        if not running.is_set():
            time.sleep(0.01)
            continue
        n += 1
        for kind, call in (
            ("health", lambda: server.get("/health", timeout=10)),
            ("impact", lambda: server.post("/impact", scenario(1 + n * 1e-7), timeout=10)),
        ):
            start = time.perf_counter()
            failure = None
            try:
                status, _, _ = call()
                if status != 200:
                    failure = f"{kind} {status}"
            except OSError as e:
                failure = f"{kind} {type(e).__name__}"
            results.put((kind, time.perf_counter() - start, failure))
        time.sleep(0.25)


class Prober:
    """The probing process and what it measured."""

    def __init__(self, server):
        self.running, self.done = multiprocessing.Event(), multiprocessing.Event()
        self.results = multiprocessing.Queue()
        self.running.set()
        self.process = multiprocessing.Process(
            target=probe_loop, args=(server.port, self.running, self.done, self.results),
            daemon=True)
        self.health, self.impact, self.failures = [], [], []

    def start(self):
        self.process.start()

    def pause(self):
        self.running.clear()
        time.sleep(0.3)  # a probe in progress ends

    def stop(self):
        self.done.set()
        deadline = time.time() + 15
        while time.time() < deadline:
            try:
                kind, took, failure = self.results.get(timeout=0.5)
            except queue.Empty:
                if not self.process.is_alive():
                    break
                continue
            (self.health if kind == "health" else self.impact).append(took)
            if failure:
                self.failures.append(failure)
        self.process.join(5)


def p99(values):
    if not values:
        return float("nan")
    values = sorted(values)
    return values[min(len(values) - 1, int(round(0.99 * (len(values) - 1))))]


ROWS = []


def attack(row, what, env=None, rss_bound=RSS_BOUND):
    def register(fn):
        ROWS.append((str(row), what, env or {}, rss_bound, fn))
        return fn
    return register


# --- the attacks: each runs against `s` and returns a list of failed checks ------------------


@attack(1, "4 x POST /fit, 5 fields, 65,536 samples, each client gone after 1 s")
def fits_abandoned(s):
    _, _, answer = s.post("/impact", scenario(samples=65536))
    history = json.loads(answer)["history"]
    body = json.dumps(dict(scenario(0.8), fit=["e0", "e_inf", "gamma", "tau_eps", "radius"],
                           measured={"time": history["time"], "force": history["force"]})
                      ).encode()
    socks = []
    for _ in range(4):
        sock = socket.create_connection(("127.0.0.1", s.port))
        sock.sendall(b"POST /fit HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n"
                     + f"content-length: {len(body)}\r\n\r\n".encode() + body)
        socks.append(sock)
    time.sleep(1)
    busy = s.metric("head_impact_solver_permits_in_use")
    for sock in socks:
        sock.close()
    time.sleep(0.2)
    failures = []
    if not busy:
        failures.append("the fits were not running")
    # The least of three reads: a probe's own small solve may hold a permit for 0.1 ms.
    left = min(s.metric("head_impact_solver_permits_in_use") for _ in range(3))
    if left != 0:
        failures.append(f"{left} solver permits still in use 0.2 s after the clients left")
    return failures


@attack(2, "POST /impact/batch of 1,000 items of 65,536 samples")
def batch_too_large(s):
    body = [scenario(1 + i * 1e-6, samples=65536) for i in range(1000)]
    status, _, answer = s.post("/impact/batch", body, timeout=60)
    problem = json.loads(answer)
    fields = [e["field"] for e in problem.get("errors", [])]
    if status != 422 or fields != ["request body"]:
        return [f"expected a 422 naming the request body, got {status} {fields}"]
    return []


@attack(3, "POST /impact/sweep, 1,000 points, history, 65,536 samples; then 4 x 250 points")
def sweep_too_large(s):
    failures = []
    body = {"base": scenario(samples=65536), "parameter": "contact.gamma",
            "range": {"min": 0.2, "max": 0.8, "points": 1000}, "history": True}
    status, _, answer = s.post("/impact/sweep", body, timeout=60)
    fields = sorted(e["field"] for e in json.loads(answer).get("errors", []))
    if status != 422 or fields != ["base.output.samples", "range.points"]:
        failures.append(f"1,000 points: expected 422 naming range.points and "
                        f"base.output.samples, got {status} {fields}")
    results = []

    def one(k):
        b = dict(body, range={"min": 0.2 + k * 0.01, "max": 0.8, "points": 250})
        results.append(s.post("/impact/sweep", b, timeout=60)[0])
    threads = [threading.Thread(target=one, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if results != [422] * 4:
        failures.append(f"4 x 250 points: {results}")
    return failures


@attack(4, "JSON array of 1,000 x 65,536 samples to /impact/batch/ndjson, answer never read",
        env={"HEAD_IMPACT_SERVER__STREAM_IDLE_TIMEOUT_MS": "3000"})
def ndjson_never_read(s):
    body = json.dumps([scenario(1 + i * 1e-6, samples=65536) for i in range(1000)]).encode()
    sock = socket.create_connection(("127.0.0.1", s.port))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 * 1024)
    sock.sendall(b"POST /impact/batch/ndjson HTTP/1.1\r\nhost: x\r\n"
                 b"content-type: application/json\r\n"
                 + f"content-length: {len(body)}\r\n\r\n".encode() + body)
    time.sleep(8)  # the idle timeout (3 s) passes with nothing read
    failures = []
    in_flight = s.metric("head_impact_requests_in_flight")
    permits = s.metric("head_impact_solver_permits_in_use")
    if in_flight != 0 or permits != 0:
        failures.append(f"after the idle timeout: in flight {in_flight}, permits {permits}")
    sock.close()
    return failures


@attack(5, "gzip: 8 clients repeating a cached 65,536-sample answer; 4 x 50-point history sweeps")
def gzip_large(s):
    failures = []
    big = scenario(samples=65536)
    s.post("/impact", big)
    encodings = []
    stop = time.time() + 5

    def repeat():
        while time.time() < stop:
            _, headers, _ = s.post("/impact", big, headers={"accept-encoding": "gzip"})
            encodings.append(headers.get("content-encoding", "identity"))

    def sweeps(k):
        b = {"base": scenario(1 + k * 1e-6), "parameter": "contact.gamma",
             "range": {"min": 0.2, "max": 0.8, "points": 50}, "history": True}
        _, headers, _ = s.post("/impact/sweep", b, headers={"accept-encoding": "gzip"})
        encodings.append(headers.get("content-encoding", "identity"))
    threads = [threading.Thread(target=repeat) for _ in range(8)]
    threads += [threading.Thread(target=sweeps, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if set(encodings) != {"identity"}:
        failures.append(f"large answers compressed: {set(encodings)}")
    _, headers, _ = s.post("/impact", scenario(), headers={"accept-encoding": "gzip"})
    if headers.get("content-encoding") != "gzip":
        failures.append("a 12 KB answer is not compressed")
    return failures


@attack(6, "8 ndjson streams that send their head and one byte (max_in_flight 10)",
        env={"HEAD_IMPACT_SERVER__MAX_IN_FLIGHT": "10",
             "HEAD_IMPACT_SERVER__STREAM_IDLE_TIMEOUT_MS": "2000"})
def stalled_streams(s):
    socks = []
    for _ in range(8):
        sock = socket.create_connection(("127.0.0.1", s.port))
        sock.sendall(b"POST /impact/batch HTTP/1.1\r\nhost: x\r\n"
                     b"content-type: application/x-ndjson\r\ntransfer-encoding: chunked\r\n"
                     b"\r\n1\r\n{\r\n")
        socks.append(sock)
    time.sleep(0.5)
    failures = []
    held = s.metric("head_impact_requests_in_flight")
    if held is None or held < 8:
        failures.append(f"the streams did not start: {held} in flight")
    time.sleep(3)  # the idle timeout passes
    held = s.metric("head_impact_requests_in_flight")
    if held != 0:
        failures.append(f"after the idle timeout: {held} in flight")
    for sock in socks:
        sock.settimeout(2)
        answer = b""
        try:
            while b"stream-idle" not in answer and b"no progress" not in answer:
                chunk = sock.recv(65536)
                if not chunk:
                    break
                answer += chunk
        except OSError:
            pass
        if b"server.stream_idle_timeout_ms" not in answer:
            failures.append("a stalled stream did not end with its idle problem")
            break
    for sock in socks:
        sock.close()
    return failures


def ndjson_upload(lines):
    return b"".join(json.dumps(scenario(1 + i * 1e-7)).encode() + b"\n" for i in range(lines))


def check_lines(answer, lines):
    got = [json.loads(line) for line in answer.splitlines() if line.strip()]
    indices = sorted(a["index"] for a in got if "result" in a)
    if indices != list(range(lines)):
        return [f"{len(indices)} of {lines} lines answered"]
    return []


@attack(9, "20,000-line ndjson upload (8 MB) sent whole before reading: urllib, requests, httpx")
def half_duplex(s):
    import httpx
    import requests
    lines = 20000
    body = ndjson_upload(lines)
    url = f"http://127.0.0.1:{s.port}/impact/batch"
    headers = {"content-type": "application/x-ndjson"}
    failures = []
    request = urllib.request.Request(url, data=body, headers=headers)
    failures += ["urllib: " + f for f in check_lines(
        urllib.request.urlopen(request, timeout=120).read(), lines)]
    failures += ["requests: " + f for f in check_lines(
        requests.post(url, data=body, headers=headers, timeout=120).content, lines)]
    failures += ["httpx: " + f for f in check_lines(
        httpx.post(url, content=body, headers=headers, timeout=120).content, lines)]
    return failures


@attack(10, "4 ndjson streams of 65,536-sample lines, reading")
def big_streams(s):
    failures = []
    results = []

    def stream(k):
        body = b"".join(json.dumps(scenario(1 + k * 1e-3 + i * 1e-7, samples=65536)).encode()
                        + b"\n" for i in range(60))
        status, _, answer = s.post("/impact/batch", body,
                                   headers={"content-type": "application/x-ndjson"},
                                   timeout=300)
        results.append(check_lines(answer, 60))
    threads = [threading.Thread(target=stream, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        failures += r
    return failures


def h2c_preface(sock):
    """The HTTP/2 client preface and an empty SETTINGS frame (prior knowledge, no TLS)."""
    sock.sendall(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00")


def closed_within(sock, seconds):
    """Whether the server closes `sock` within `seconds` (whatever it sends first)."""
    sock.settimeout(seconds)
    end = time.time() + seconds
    try:
        while time.time() < end:
            if not sock.recv(65536):
                return True
    except ConnectionResetError:
        return True
    except OSError:
        return False
    return False


@attack(7, "h2c: 50 idle, ping-only and unfinished-header connections, max_connections 52",
        env={"HEAD_IMPACT_SERVER__MAX_CONNECTIONS": "52",
             "HEAD_IMPACT_SERVER__IDLE_TIMEOUT_MS": "1000",
             "HEAD_IMPACT_SERVER__HEADER_READ_TIMEOUT_MS": "1000"})
def h2c_idle(s):
    import h2.config
    import h2.connection
    socks = []
    for k in range(50):
        sock = socket.create_connection(("127.0.0.1", s.port))
        h2c_preface(sock)
        if k % 3 == 1:  # a PING now and then
            conn = h2.connection.H2Connection(h2.config.H2Configuration(client_side=True))
            conn.initiate_connection()
            conn.ping(b"12345678")
            sock.sendall(conn.data_to_send())
        elif k % 3 == 2:  # a HEADERS frame without END_HEADERS, never continued
            sock.sendall(b"\x00\x00\x05\x01\x00\x00\x00\x00\x01" + b"\x82\x86\x84\x41\x8a")
        socks.append(sock)
    failures = []
    closed = sum(closed_within(sock, 4.0) for sock in socks)
    if closed != 50:
        failures.append(f"{closed} of 50 h2c connections closed within 4 s")
    for sock in socks:
        sock.close()
    status, _, _ = s.get("/health")
    if status != 200:
        failures.append(f"/health after: {status}")
    return failures


@attack(8, "500 made-up methods and 2,000 requests with 30 KB methods")
def made_up_methods(s):
    before = len(s.get("/metrics")[2])

    def send(method):
        sock = socket.create_connection(("127.0.0.1", s.port))
        sock.sendall(method + b" /health HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n")
        sock.settimeout(5)
        try:
            while sock.recv(65536):
                pass
        except OSError:
            pass
        sock.close()
    for k in range(500):
        send(f"M{k:03d}".encode())
    for k in range(2000):
        send(b"X" * 30000 + str(k).encode())
    after = len(s.get("/metrics")[2])
    if after - before > 16 * 1024:
        return [f"/metrics grew by {after - before} bytes"]
    return []


@attack(11, "x-request-id of 64 KB and not printable ASCII")
def request_ids(s):
    failures = []
    for sent in (b"a" * 65536, b"caf\xc3\xa9 au lait"):
        sock = socket.create_connection(("127.0.0.1", s.port))
        sock.sendall(b"GET /health HTTP/1.1\r\nhost: x\r\nconnection: close\r\nx-request-id: "
                     + sent + b"\r\n\r\n")
        answer = b""
        sock.settimeout(5)
        try:
            while chunk := sock.recv(65536):
                answer += chunk
        except OSError:
            pass
        sock.close()
        head = answer.split(b"\r\n\r\n", 1)[0].lower()
        echoed = [line for line in head.split(b"\r\n") if line.startswith(b"x-request-id:")]
        if len(echoed) != 1 or len(echoed[0].split(b":", 1)[1].strip()) != 36:
            failures.append(f"id of {len(sent)} bytes answered with {echoed[:1]!r:.80}")
    return failures


@attack(12, "output.times with -0.0, then with 0.0")
def negative_zero(s):
    answers = []
    for zero in ("-0.0", "0.0"):
        body = json.dumps(scenario())[:-1] + ', "output": {"times": [' + zero + ', 1e-6]}}'
        status, _, answer = s.post("/impact", body.encode())
        answers.append(json.loads(answer)["history"]["time"][0])
        status, _, csv = s.post("/impact/csv", body.encode())
        if csv.split(b"\n")[1].startswith(b"-"):
            return [f"the CSV of {zero} starts with a minus"]
    if answers != [0.0, 0.0] or any(str(a).startswith("-") for a in answers):
        return [f"history.time[0]: {answers}"]
    return []


def main():
    table = []
    failed = False
    for row, what, env, rss_bound, fn in sorted(ROWS, key=lambda r: int(r[0])):
        if ONLY and row not in ONLY:
            continue
        s = Server(env)
        try:
            baseline = s.status("VmRSS")
            prober = Prober(s)
            prober.start()
            time.sleep(0.6)
            failures = fn(s)
            prober.pause()
            gone = s.cpu()
            time.sleep(2)
            cpu_after = s.cpu() - gone
            peak = s.status("VmHWM")
            time.sleep(1)
            rss_after = s.status("VmRSS")
            prober.stop()
            if cpu_after >= CPU_AFTER_BOUND:
                failures.append(f"{cpu_after:.2f} CPU-s after the client was gone")
            if peak > rss_bound:
                failures.append(f"peak RSS {peak / MIB:.0f} MiB over {rss_bound / MIB:.0f} MiB")
            health, impact = p99(prober.health), p99(prober.impact)
            if health >= HEALTH_BOUND:
                failures.append(f"/health p99 {health * 1e3:.0f} ms")
            if impact >= IMPACT_BOUND:
                failures.append(f"/impact p99 {impact * 1e3:.0f} ms")
            failures += [f"probe failed: {f}" for f in prober.failures[:3]]
        finally:
            s.stop()
        failed |= bool(failures)
        table.append(
            f"| {row} | {what} | {cpu_after:.3f} | {peak / MIB:.0f} | {baseline / MIB:.0f} -> "
            f"{rss_after / MIB:.0f} | {health * 1e3:.1f} (median {statistics.median(prober.health) * 1e3:.1f}) | "
            f"{impact * 1e3:.1f} (median {statistics.median(prober.impact) * 1e3:.1f}) | "
            f"{'ok' if not failures else '; '.join(failures)} |")
        print(table[-1], flush=True)
    print()
    print("| # | attack | CPU-s after the client | peak RSS MiB | RSS MiB before -> 3 s after "
          "| /health p99 ms | small /impact p99 ms | checks |")
    print("|---|---|---|---|---|---|---|---|")
    for line in table:
        print(line)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
