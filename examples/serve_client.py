"""A client of `cgrid serve` (Python standard library + NumPy): set a design, read points."""
import io, json, sys, urllib.request
import numpy as np

BASE = sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8750"

def call(method, path, body=None, ctype="application/json", npy=False):
    r = urllib.request.Request(BASE + path, data=body, method=method, headers={"Content-Type": ctype})
    if npy: r.add_header("Accept", "application/x-npy")
    with urllib.request.urlopen(r) as f:
        data = f.read()
        return np.load(io.BytesIO(data)) if npy else json.loads(data), f.headers["Cgrid-Revision"]

info, _ = call("GET", "/v1/info")
_, rev = call("PUT", "/v1/design", json.dumps({"set": {info["design_variables"][-3]["name"]: 0.01}}).encode())
x, _ = call("GET", "/v1/geometries/%s/points?revision=%s" % (info["geometries"][0]["name"], rev), npy=True)
print("revision", rev, "points", x.shape, "largest y", x[:, 1].max())
