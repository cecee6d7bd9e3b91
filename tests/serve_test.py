"""End-to-end test of `cgrid serve`: traffic to 127.0.0.1 only, every loop
bounded in count and time, the server started on a free port and stopped
at the end.

usage: serve_test.py CGRID SOURCE_DIR WORK_DIR
       serve_test.py --role aero|structure BASE_URL WORK_DIR REVISION (a client process)
"""
import io
import json
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import numpy as np

FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what, file=sys.stderr)


def req(base, method, path, data=None, ctype=None, accept=None, timeout=60):
    r = urllib.request.Request(base + path, data=data, method=method)
    if ctype:
        r.add_header("Content-Type", ctype)
    if accept:
        r.add_header("Accept", accept)
    try:
        with urllib.request.urlopen(r, timeout=timeout) as f:
            return f.status, f.headers, f.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers, e.read()


def npy(a):
    b = io.BytesIO()
    np.save(b, np.ascontiguousarray(a, dtype="<f8"))
    return b.getvalue()


def unnpy(body):
    return np.load(io.BytesIO(body))


def err_code(body):
    try:
        return json.loads(body)["error"]["code"]
    except (ValueError, KeyError, TypeError):
        return None


# ---- the client processes --------------------------------------------------
def structure_points():
    rng = np.random.default_rng(7)
    return np.c_[rng.uniform(-0.24, 1.24, 500), rng.uniform(-0.29, 0.29, 500)]


def seed_of(n, k):
    return np.random.default_rng(k).uniform(-1, 1, (n, 2))


def role(which, base, work, rev):
    """aero: reads the airfoil; structure: registers its points. Both read
    points at revision `rev` and a VJP, and save what they got."""
    if which == "structure":
        pts = structure_points()
        s, _, body = req(base, "POST", "/v1/pointsets?name=structure&grids=box", npy(pts),
                         "application/x-npy")
        if s != 201:
            sys.exit("structure: register answered %d %s" % (s, body[:200]))
        path, n, k = "/v1/pointsets/structure", len(pts), 2
    else:
        path, n, k = "/v1/geometries/airfoil", 201, 1
    s, h, body = req(base, "GET", path + "/points?revision=%s" % rev, accept="application/x-npy")
    if s != 200 or h.get("Cgrid-Revision") != rev:
        sys.exit("%s: points answered %d, revision %s" % (which, s, h.get("Cgrid-Revision")))
    np.save(os.path.join(work, which + "_points.npy"), unnpy(body))
    s, h, jbody = req(base, "GET", path + "/points?revision=%s" % rev)  # the same as JSON
    np.save(os.path.join(work, which + "_points_json.npy"), np.array(json.loads(jbody)["points"]))
    s, _, body = req(base, "POST", path + "/vjp", npy(seed_of(n, k)), "application/x-npy",
                     "application/x-npy")
    if s != 200:
        sys.exit("%s: vjp answered %d %s" % (which, s, body[:200]))
    np.save(os.path.join(work, which + "_vjp.npy"), unnpy(body))


# ---- the server ------------------------------------------------------------
class Server:
    def __init__(self, cgrid, case, *flags):
        self.p = subprocess.Popen([cgrid, "serve", case, "--port", "0"] + list(flags),
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines = []
        deadline = time.time() + 120
        self.base = None
        while time.time() < deadline and self.base is None:
            r, _, _ = select.select([self.p.stdout], [], [], 1.0)
            if r:
                line = self.p.stdout.readline()
                if not line:
                    break
                self.lines.append(line)
                if "listening on http" in line:
                    self.base = line.split("listening on ")[1].strip()
                    self.lines.append(self.p.stdout.readline())  # what security is on
        if self.base is None:
            self.p.kill()
            raise SystemExit("server did not start: %s %s" % (self.lines, self.p.stderr.read()))
        self.port = int(self.base.rsplit(":", 1)[1])

    def stop(self, sig=signal.SIGTERM, timeout=30):
        if self.p.poll() is None:
            self.p.send_signal(sig)
        try:
            return self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            self.p.wait(10)
            return None


def write_dv(path, names, D):
    with open(path, "w") as f:
        for n, v in zip(names, D):
            f.write("%s %r\n" % (n, float(v)))


def read_points(path):
    rows = [l.split() for l in open(path) if l.strip() and not l[0].isalpha()]
    return np.array([[float(a) for a in r] for r in rows])


def read_dv(path):
    return np.array([float(l.split()[1]) for l in open(path) if l.strip() and l[0] != "#"])


def test_routes(cgrid, src, base):
    """The route table (cgrid serve --routes) is the OpenAPI document's paths;
    the server answers each route and the document it serves is the file."""
    out = subprocess.run([cgrid, "serve", "--routes"], capture_output=True, text=True, timeout=30)
    table = {tuple(l.split(" ", 1)) for l in out.stdout.splitlines() if l.strip()}
    doc = json.load(open(os.path.join(src, "docs", "openapi.json")))
    documented = {(m.upper(), p) for p, ops in doc["paths"].items() for m in ops}
    check(doc.get("openapi", "").startswith("3.1"), "openapi version is %s" % doc.get("openapi"))
    check(table == documented, "routes not documented: %s; documented, not routes: %s"
          % (sorted(table - documented), sorted(documented - table)))
    s, _, body = req(base, "GET", "/v1/openapi.json")
    check(s == 200 and json.loads(body) == doc, "GET /v1/openapi.json is not docs/openapi.json")
    names = {"geometries": "airfoil", "pointsets": "structure", "grids": "box"}
    for method, path in sorted(table):
        p = path
        for k, v in names.items():
            p = p.replace("/%s/{name}" % k, "/%s/%s" % (k, v))
        s, _, body = req(base, method, p, b"{}" if method in ("PUT", "POST") else None,
                         "application/json" if method in ("PUT", "POST") else None)
        check(err_code(body) not in ("no_route", "method_not_allowed") and s != 405,
              "%s %s is in the table but answers %d %s" % (method, p, s, body[:100]))
    s, h, body = req(base, "GET", "/")
    check(s == 200 and h.get("Content-Type", "").startswith("text/html") and b"<canvas" in body
          and b"://" not in body, "the page: %d %s, or it loads something from elsewhere"
          % (s, h.get("Content-Type")))
    s, _, body = req(base, "GET", "/v1/nothing")
    check(s == 404 and err_code(body) == "no_route", "unknown route answers %d %s" % (s, body))


def test_clients(cgrid, src, work, base):
    s, _, body = req(base, "GET", "/v1/health")
    check(s == 200 and json.loads(body) == {"status": "ok"}, "health: %d %s" % (s, body))
    s, h, body = req(base, "GET", "/v1/info")
    info = json.loads(body)
    names = [d["name"] for d in info["design_variables"]]
    ndv = len(names)
    check(ndv == 16 and info["revision"] == 0 and h.get("Cgrid-Revision") == "0",
          "info: %d design variables, revision %s" % (ndv, info.get("revision")))
    check(info["geometries"] == [{"name": "airfoil", "points": 201, "dim": 2}],
          "info geometries %s" % info["geometries"])
    # the optimizer: revision 1 whole, revision 2 by name, a stale write refused
    D1 = np.random.default_rng(3).uniform(-0.01, 0.01, ndv)
    s, h, body = req(base, "PUT", "/v1/design",
                     json.dumps({"values": D1.tolist(), "if_revision": 0}).encode(),
                     "application/json")
    check(s == 200 and json.loads(body)["revision"] == 1 and h.get("Cgrid-Revision") == "1",
          "PUT revision 1: %d %s" % (s, body[:200]))
    check(np.array_equal(np.array(json.loads(body)["values"]), D1),
          "PUT echoes other values than sent")
    s, _, body = req(base, "PUT", "/v1/design", json.dumps({"set": {"box.jmax.2": 0.02},
                                                           "if_revision": 1}).encode(),
                     "application/json")
    check(s == 200 and json.loads(body)["revision"] == 2, "PUT revision 2: %d %s" % (s, body))
    s, _, body = req(base, "PUT", "/v1/design", json.dumps({"set": {"box.jmax.2": 0.03},
                                                           "if_revision": 1}).encode(),
                     "application/json")
    check(s == 409 and err_code(body) == "stale_revision", "stale if_revision: %d %s" % (s, body))
    s, _, body = req(base, "PUT", "/v1/design?if_revision=0", npy(D1), "application/x-npy")
    check(s == 409, "stale ?if_revision with a .npy body: %d" % s)
    s, h, body = req(base, "GET", "/v1/design?revision=1", accept="application/x-npy")
    check(s == 200 and unnpy(body).tobytes() == D1.tobytes() and h.get("Cgrid-Revision") == "1",
          "GET design revision 1 differs from what was PUT")
    # two client processes, at revision 1 (the current one is 2)
    procs = [subprocess.Popen([sys.executable, __file__, "--role", r, base, work, "1"])
             for r in ("structure", "aero")]
    for p in procs:
        check(p.wait(120) == 0, "client process %s exited %s" % (p.args[2], p.returncode))
    # reference: the same case with the structure points as a geometry file
    np.save(os.path.join(work, "structure.npy"), structure_points())
    case = open(os.path.join(src, "examples", "naca0012.yaml")).read()
    case = case.replace("geometries:\n", "geometries:\n  - {name: structure, file: structure.npy}\n")
    with open(os.path.join(work, "both.yaml"), "w") as f:
        f.write(case)
    write_dv(os.path.join(work, "d1.dv"), names, D1)
    env = dict(os.environ, CGRID_DEVICE=os.environ.get("CGRID_DEVICE", "ref"))
    out = os.path.join(work, "ref")
    r = subprocess.run([cgrid, "deform", os.path.join(work, "both.yaml"), "--dv",
                        os.path.join(work, "d1.dv"), "-o", out], capture_output=True, timeout=300,
                       env=env)
    check(r.returncode == 0, "cgrid deform: %s" % r.stderr)
    got_s = np.load(os.path.join(work, "structure_points.npy"))
    ref_s = np.load(os.path.join(out, "structure.npy"))
    check(got_s.tobytes() == ref_s.tobytes(),
          "point set at revision 1 differs from cgrid deform: max %g (tolerance: 0, same bits)"
          % np.abs(got_s - ref_s).max())
    check(np.abs(got_s - structure_points()).max() > 1e-4, "the point set did not move")
    got_a = np.load(os.path.join(work, "aero_points.npy"))
    ref_a = read_points(os.path.join(out, "airfoil.dat"))  # 17 significant digits: exact
    check(got_a.shape == ref_a.shape and np.array_equal(got_a, ref_a),
          "airfoil at revision 1 differs from cgrid deform (tolerance: 0)")
    for who in ("aero", "structure"):
        j = np.load(os.path.join(work, who + "_points_json.npy"))
        check(j.tobytes() == np.load(os.path.join(work, who + "_points.npy")).tobytes(),
              "%s: JSON and .npy points differ (tolerance: 0)" % who)
    for who, geom, n, k in (("aero", "airfoil", 201, 1), ("structure", "structure", 500, 2)):
        seed = os.path.join(work, who + "_seed.txt")
        np.savetxt(seed, seed_of(n, k), fmt="%.17g")
        g = os.path.join(work, who + "_vjp.dv")
        r = subprocess.run([cgrid, "vjp", os.path.join(work, "both.yaml"), "--geometry", geom,
                            "--seed", seed, "-o", g], capture_output=True, timeout=300, env=env)
        check(r.returncode == 0, "cgrid vjp: %s" % r.stderr)
        got = np.load(os.path.join(work, who + "_vjp.npy"))
        check(np.array_equal(got, read_dv(g)),
              "%s: served VJP differs from cgrid vjp (tolerance: 0)" % who)
    # revision 2 differs, revision 1 again gives the same bits
    s, h, body = req(base, "GET", "/v1/pointsets/structure/points", accept="application/x-npy")
    check(h.get("Cgrid-Revision") == "2" and unnpy(body).tobytes() != got_s.tobytes(),
          "current revision: %s, points equal to revision 1's" % h.get("Cgrid-Revision"))
    s, h, body = req(base, "GET", "/v1/pointsets/structure/points?revision=1",
                     accept="application/x-npy")
    check(unnpy(body).tobytes() == got_s.tobytes(), "revision 1 read again differs")
    # JVP and Jacobian agree: J e_k is column k
    s, _, body = req(base, "GET", "/v1/pointsets/structure/jacobian", accept="application/x-npy")
    J = unnpy(body)
    check(J.shape == (1000, ndv), "Jacobian shape %s" % (J.shape,))
    e = np.zeros(ndv)
    e[5] = 1
    s, _, body = req(base, "POST", "/v1/pointsets/structure/jvp", npy(e), "application/x-npy",
                     "application/x-npy")
    check(np.abs(unnpy(body).ravel() - J[:, 5]).max() <= 1e-12,
          "JVP(e_5) differs from Jacobian column 5 by more than 1e-12")
    return ndv


def test_atomic(base, ndv):
    """Writers replace the whole design while readers read it: every answer
    is one revision's vector, whole (bounded: 40 writes, 4 x 60 reads)."""
    wrote, seen, lock = {}, [], threading.Lock()

    def writer():
        for c in range(40):
            v = 1e-4 * (c + 1)
            s, h, body = req(base, "PUT", "/v1/design",
                             json.dumps({"values": [v] * ndv}).encode(), "application/json")
            if s == 200:
                with lock:
                    wrote[json.loads(body)["revision"]] = v

    def reader():
        for _ in range(60):
            s, h, body = req(base, "GET", "/v1/design")
            j = json.loads(body)
            with lock:
                seen.append((j["revision"], h.get("Cgrid-Revision"), j["values"]))
    ts = [threading.Thread(target=writer)] + [threading.Thread(target=reader) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join(120)
    check(len(wrote) == 40, "%d of 40 writes answered" % len(wrote))
    first = min(wrote) if wrote else 0  # reads before it see the revision before the writes
    mixed = [x for x in seen if str(x[0]) != x[1] or
             (x[0] in wrote and x[2] != [wrote[x[0]]] * ndv) or (x[0] not in wrote and
                                                                  x[0] >= first)]
    check(len(seen) == 240 and not mixed,
          "%d reads, %d of them not one revision's whole vector: %s" % (len(seen), len(mixed),
                                                                       mixed[:2]))


def test_errors(base, ndv):
    def put(body, ctype="application/json"):
        return req(base, "PUT", "/v1/design", body, ctype)
    cases = [
        (lambda: put(b'{"values": [1, 2'), 400, "malformed_json"),
        (lambda: put(b'[1, 2]'), 400, "malformed_json"),
        (lambda: put(b'{"values": [1, 2]}'), 422, "wrong_size"),
        (lambda: put(b'{"set": {"box.nothing": 1}}'), 422, "unknown_name"),
        (lambda: put(b'{"set": {"box.jmin.1": "x"}}'), 422, "invalid"),
        (lambda: put(b'{"values": [NaN]}'), 400, "malformed_json"),
        (lambda: put(npy(np.full(ndv, np.nan)), "application/x-npy"), 422, "not_finite"),
        (lambda: put(npy(np.zeros((ndv, 2))), "application/x-npy"), 422, "wrong_size"),
        (lambda: put(b"\x93NUMPY garbage", "application/x-npy"), 400, "malformed_npy"),
        (lambda: put(b'{"values": []}', "text/plain"), 415, "unsupported_media_type"),
        (lambda: put(b'{"set": {}, "if_revision": -3}'), 400, "bad_revision"),
        (lambda: req(base, "GET", "/v1/design?revision=x1"), 400, "bad_revision"),
        (lambda: req(base, "GET", "/v1/design?revision=999"), 404, "revision_not_found"),
        (lambda: req(base, "GET", "/v1/geometries/nothing/points"), 404, "not_found"),
        (lambda: req(base, "GET", "/v1/geometries/structure/points"), 404, "not_found"),
        (lambda: req(base, "GET", "/v1/geometries/a%20b/points"), 404, "not_found"),
        (lambda: req(base, "POST", "/v1/geometries/airfoil/vjp", npy(np.zeros((200, 2))),
             "application/x-npy"), 422, "wrong_size"),
        (lambda: req(base, "POST", "/v1/geometries/airfoil/jvp", b'{"vector": [1]}',
             "application/json"), 422, "wrong_size"),
        (lambda: req(base, "POST", "/v1/pointsets", b'{"name": "structure", "points": [[0, 0]]}',
             "application/json"), 409, "duplicate"),
        (lambda: req(base, "POST", "/v1/pointsets", b'{"name": "far", "points": [[5, 5]]}',
             "application/json"), 422, "invalid"),
        (lambda: req(base, "POST", "/v1/pointsets", b'{"name": "../x", "points": [[0, 0]]}',
             "application/json"), 422, "invalid"),
        (lambda: req(base, "POST", "/v1/pointsets", b'{"name": "g", "grids": ["no"], "points": [[0, 0]]}',
             "application/json"), 422, "unknown_name"),
    ]
    for call, want, code in cases:
        s, _, body = call()
        check(s == want and err_code(body) == code,
              "expected %d %s, got %d %s" % (want, code, s, body[:160]))
        s, _, body = req(base, "GET", "/v1/design")  # each refused input is followed by a success
        check(s == 200, "GET /v1/design after a refused request: %d" % s)


def raw(port, data, timeout=10):
    c = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    c.sendall(data)
    return c


def read_all(c, deadline):
    out = b""
    while time.time() < deadline:
        try:
            b = c.recv(65536)
        except (ConnectionResetError, socket.timeout):
            break
        if not b:
            break
        out += b
    return out


def test_faults(cgrid, src):
    case = os.path.join(src, "examples", "naca0012.yaml")
    srv = Server(cgrid, case, "--max-body", "65536", "--request-timeout", "2", "--threads", "2")
    base, port = srv.base, srv.port
    try:
        # body over the limit by its Content-Length: 413 before the body is read
        big = npy(np.zeros((10000, 2)))
        s, _, body = req(base, "POST", "/v1/pointsets?name=big", big, "application/x-npy")
        check(s == 413 and err_code(body) == "body_too_large", "over --max-body: %d %s" % (s, body))
        # the same without a length (chunked): read, dropped, 413 at its end
        chunk = b" " * 70000
        c = raw(port, b"PUT /v1/design HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
                + b"%x\r\n" % len(chunk) + chunk + b"\r\n0\r\n\r\n")
        data = read_all(c, time.time() + 20)
        c.close()
        check(data.startswith(b"HTTP/1.1 413") and b"body_too_large" in data,
              "chunked body over --max-body: %r" % data[:100])
        # client gone in the middle of an upload
        c = raw(port, b"PUT /v1/design HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                b"Content-Length: 50000\r\n\r\n" + b"{\"values\": [" + b"0, " * 1000)
        c.close()
        s, _, _ = req(base, "GET", "/v1/health")
        check(s == 200, "health after a client left mid-upload: %d" % s)
        # a client sending a byte a second is cut at --request-timeout while others are served
        slow = raw(port, b"G")
        t0, served, cut = time.time(), 0, None
        request = b"ET /v1/health HTTP/1.1\r\nHost: x\r\n\r\n"
        for i in range(8):  # at most 8 s
            try:
                slow.sendall(request[i:i + 1])
            except OSError:
                cut = time.time() - t0
                break
            s, _, _ = req(base, "GET", "/v1/health", timeout=5)
            served += s == 200
            slow.settimeout(1.0)
            try:
                if slow.recv(1024) == b"":
                    cut = time.time() - t0
                    break
            except socket.timeout:
                pass
        check(cut is not None and 1.5 <= cut <= 5, "slow client cut after %s s (timeout 2 s)" % cut)
        check(served >= 2, "only %d requests served while the slow client was connected" % served)
        slow.close()
        s, _, _ = req(base, "GET", "/v1/health")
        check(s == 200, "health after the slow client: %d" % s)
        # SIGTERM during load: every answer is whole, the exit is 0
        stop, results, lock = time.time() + 20, [], threading.Lock()

        def load(k):
            while time.time() < stop:
                try:
                    c = raw(port, b"GET /v1/geometries/airfoil/points HTTP/1.1\r\nHost: x\r\n"
                            b"Connection: close\r\n\r\n", timeout=10)
                except OSError:
                    return  # listening has stopped
                data = read_all(c, time.time() + 10)
                c.close()
                with lock:
                    results.append(data)
        threads = [threading.Thread(target=load, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        rc = srv.stop(signal.SIGTERM)
        for t in threads:
            t.join(30)
        check(rc == 0, "exit status after SIGTERM under load: %s" % rc)
        whole = 0
        for d in results:
            if not d:
                continue  # closed before an answer began: no half answer
            head, _, body = d.partition(b"\r\n\r\n")
            length = [int(l.split(b":")[1]) for l in head.split(b"\r\n")
                      if l.lower().startswith(b"content-length:")]
            ok = length and len(body) == length[0]
            if ok and head.startswith(b"HTTP/1.1 200"):
                ok = len(json.loads(body)["points"]) == 201
                whole += 1
            check(ok, "half answer during the drain: %r" % d[:120])
        check(whole >= 4, "only %d answers under load" % whole)
    finally:
        srv.stop(signal.SIGKILL)


def test_security(cgrid, src, work):
    case = os.path.join(src, "examples", "naca0012.yaml")
    r = subprocess.run([cgrid, "serve", case, "--host", "127.0.0.2", "--port", "0"],
                       capture_output=True, text=True, timeout=120)
    check(r.returncode == 2 and "without --token-file" in r.stderr,
          "127.0.0.2 without a token: exit %d %s" % (r.returncode, r.stderr))
    tok = os.path.join(work, "token")
    with open(tok, "w") as f:
        f.write("0123456789abcdef0123\n")
    os.chmod(tok, 0o600)
    r = subprocess.run([cgrid, "serve", case, "--host", "127.0.0.2", "--port", "0",
                        "--token-file", tok], capture_output=True, text=True, timeout=120)
    check(r.returncode == 2 and "--insecure" in r.stderr,
          "token without TLS: exit %d %s" % (r.returncode, r.stderr))
    srv = Server(cgrid, case, "--token-file", tok)
    try:
        check(any("bearer token required" in l for l in srv.lines), "start-up does not say token")
        s, _, body = req(srv.base, "GET", "/v1/health")
        check(s == 401 and err_code(body) == "unauthorized", "no token: %d" % s)
        for bad in ("Bearer 0123456789abcdef012", "Bearer 0123456789abcdef01234",
                    "Bearer 0123456789abcdef0124", "Basic 0123456789abcdef0123"):
            r2 = urllib.request.Request(srv.base + "/v1/health", headers={"Authorization": bad})
            try:
                urllib.request.urlopen(r2, timeout=30)
                check(False, "token '%s' accepted" % bad)
            except urllib.error.HTTPError as e:
                check(e.code == 401, "token '%s': %d" % (bad, e.code))
        r2 = urllib.request.Request(srv.base + "/v1/health",
                                    headers={"Authorization": "Bearer 0123456789abcdef0123"})
        with urllib.request.urlopen(r2, timeout=30) as f:
            check(f.status == 200, "right token: %d" % f.status)
    finally:
        rc = srv.stop()
        check(rc == 0, "exit status after SIGTERM: %s %s" % (rc, srv.p.stderr.read()[-2000:]))


def test_unix(cgrid, src, work):
    """A Unix socket (mode 0600) needs no token; it is removed at exit."""
    path = os.path.join(work, "cgrid.sock")
    p = subprocess.Popen([cgrid, "serve", os.path.join(src, "examples", "naca0012.yaml"),
                          "--unix", path], stdout=subprocess.PIPE, text=True)
    try:
        line = ""
        deadline = time.time() + 120
        while time.time() < deadline and "listening" not in line:
            if select.select([p.stdout], [], [], 1.0)[0]:
                line = p.stdout.readline()
        check(os.path.exists(path) and (os.stat(path).st_mode & 0o777) == 0o600,
              "Unix socket missing or not mode 0600")
        c = socket.socket(socket.AF_UNIX)
        c.settimeout(30)
        c.connect(path)
        c.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        data = read_all(c, time.time() + 30)
        c.close()
        check(data.startswith(b"HTTP/1.1 200") and data.endswith(b'{"status":"ok"}'),
              "health over the Unix socket: %r" % data[:100])
    finally:
        p.send_signal(signal.SIGTERM)
        check(p.wait(30) == 0, "exit status of the Unix socket server")
    check(not os.path.exists(path), "the Unix socket is left behind")


def test_tls(cgrid, src, work):
    """127.0.0.2 with a token and a self-made certificate: HTTPS only."""
    import ssl
    cert, key, tok = (os.path.join(work, n) for n in ("cert.pem", "key.pem", "token"))
    r = subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                        "-subj", "/CN=127.0.0.2", "-addext", "subjectAltName=IP:127.0.0.2",
                        "-keyout", key, "-out", cert], capture_output=True, timeout=120)
    check(r.returncode == 0, "openssl req: %s" % r.stderr)
    srv = Server(cgrid, os.path.join(src, "examples", "naca0012.yaml"), "--host", "127.0.0.2",
                 "--token-file", tok, "--tls-cert", cert, "--tls-key", key)
    try:
        check(srv.base.startswith("https://127.0.0.2:") and "TLS" in srv.lines[-1],
              "start-up: %s" % srv.lines)
        ctx = ssl.create_default_context(cafile=cert)
        hdr = {"Authorization": "Bearer 0123456789abcdef0123"}
        with urllib.request.urlopen(urllib.request.Request(srv.base + "/v1/info", headers=hdr),
                                    context=ctx, timeout=30) as f:
            check(f.status == 200 and json.loads(f.read())["revision"] == 0, "info over TLS")
        try:
            urllib.request.urlopen(srv.base + "/v1/health", context=ctx, timeout=30)
            check(False, "no token accepted over TLS")
        except urllib.error.HTTPError as e:
            check(e.code == 401, "no token over TLS: %d" % e.code)
        try:  # plain HTTP to the TLS port gets no answer
            urllib.request.urlopen(srv.base.replace("https", "http") + "/v1/health", timeout=30)
            check(False, "plain HTTP answered on the TLS port")
        except (urllib.error.URLError, ConnectionError, OSError):
            pass
    finally:
        check(srv.stop() == 0, "exit status of the TLS server")


def test_signal_in_build(cgrid, work):
    """SIGTERM while the case builds (threads of the build included) waits for
    the build, then drains and exits 0."""
    case = os.path.join(work, "slow.yaml")
    with open(case, "w") as f:
        f.write("geometries:\n  - {name: airfoil, naca: \"0012\", points: 201}\n"
                "control_grids:\n  - name: box\n    dims: [161, 81]\n"
                "    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n    faces:\n"
                "      jmin: {type: design, even: 12, direction: [0, 1]}\n"
                "      jmax: {type: design, even: 12, direction: [0, 1]}\n")
    env = dict(os.environ, CGRID_TABLE_CACHE="0")
    p = subprocess.Popen([cgrid, "serve", case, "--port", "0"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    try:
        out, err = p.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    check(p.returncode == 0 and "stopped" in out,
          "SIGTERM during the build: exit %s, %s %s" % (p.returncode, out[-300:], err[-300:]))


def main():
    if sys.argv[1] == "--role":
        role(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5])
        return 0
    cgrid, src, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    srv = Server(cgrid, os.path.join(src, "examples", "naca0012.yaml"))
    try:
        ndv = test_clients(cgrid, src, work, srv.base)
        test_routes(cgrid, src, srv.base)
        test_errors(srv.base, ndv)
        test_atomic(srv.base, ndv)
        r = subprocess.run([sys.executable, os.path.join(src, "examples", "serve_client.py"),
                            srv.base], capture_output=True, text=True, timeout=120)
        check(r.returncode == 0 and "points (201, 2)" in r.stdout,
              "examples/serve_client.py: %s %s" % (r.stdout, r.stderr))
    finally:
        rc = srv.stop()
    check(rc == 0, "exit status after SIGTERM: %s" % rc)
    test_faults(cgrid, src)
    test_security(cgrid, src, work)
    test_unix(cgrid, src, work)
    test_signal_in_build(cgrid, work)
    test_tls(cgrid, src, work)
    print("serve_test: %d failure(s)" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
