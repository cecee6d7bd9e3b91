"""The page of `cgrid serve` in headless Chromium (selenium): it draws, has a
slider per design variable (filtered by name), and a slider writes a new
revision through the API. Exit 77 (skip) without selenium or chromium.

usage: serve_page_test.py CGRID SOURCE_DIR
"""
import json
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
except ImportError:
    print("serve_page_test: no selenium (apt-get install python3-selenium): skipped")
    sys.exit(77)
import serve_test as st  # noqa: E402  (the server helper and the checks)

DRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def wait_for(what, fn, seconds=60):
    deadline = time.time() + seconds
    while time.time() < deadline:
        v = fn()
        if v:
            return v
        time.sleep(0.25)
    st.check(False, "timed out waiting for " + what)
    return None


def main():
    cgrid, src = sys.argv[1:3]
    if not os.path.exists(DRIVER) or not shutil.which("chromium"):
        print("serve_page_test: no chromium / chromedriver: skipped")
        return 77
    srv = st.Server(cgrid, os.path.join(src, "examples", "naca0012.yaml"))
    base = srv.base
    try:
        s, _, _ = st.req(base, "POST", "/v1/pointsets", json.dumps(
            {"name": "fem", "points": st.structure_points().tolist()}).encode(), "application/json")
        st.check(s == 201, "register: %d" % s)
        s, _, _ = st.req(base, "PUT", "/v1/design", b'{"set": {"box.jmax.3": 0.02}}',
                         "application/json")
        opts = webdriver.ChromeOptions()
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--window-size=1000,700"):
            opts.add_argument(a)
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        d = webdriver.Chrome(service=Service(DRIVER), options=opts)
        d.set_page_load_timeout(60)
        try:
            d.get(base + "/")
            status = wait_for("the page to draw revision 1",
                              lambda: "revision 1," in d.find_element("id", "status").text and
                              d.find_element("id", "status").text)
            st.check(status is not None, "page status: %s" % d.find_element("id", "status").text)
            n = len(d.find_elements("css selector", "#dvs input[type=range]"))
            st.check(n == 16, "%d sliders, expected 16" % n)
            inked = d.execute_script(
                "const c=document.getElementById('c'),g=c.getContext('2d');"
                "const p=g.getImageData(0,0,c.width,c.height).data;let n=0;"
                "for(let i=0;i<p.length;i+=4) if(p[i+3]&&(p[i]<200||p[i+1]<200||p[i+2]<200)) n++;"
                "return n;")
            st.check(inked > 2000, "only %s drawn pixels on the canvas" % inked)
            f = d.find_element("id", "filter")
            f.send_keys("jmin")
            n = len(d.find_elements("css selector", "#dvs input[type=range]"))
            st.check(n == 8, "%d sliders after filtering 'jmin', expected 8" % n)
            d.execute_script(  # drag the first slider (box.jmin.0) to 0.01
                "const s=document.querySelector('#dvs input[type=range]');s.value=0.01;"
                "s.dispatchEvent(new Event('input'));")

            def written():
                _, _, b = st.req(base, "GET", "/v1/design")
                j = json.loads(b)
                return j if j["revision"] >= 2 else None
            j = wait_for("the slider's revision", written)
            if j:
                st.check(abs(j["values"][0] - 0.01) < 1e-3 and abs(j["values"][11] - 0.02) < 1e-15,
                         "design after the slider: %s" % j["values"])
                wait_for("the page to show revision %d" % j["revision"],
                         lambda: ("revision %d," % j["revision"]) in
                         d.find_element("id", "status").text)
            errors = [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]
            st.check(not errors, "browser console errors: %s" % errors)
        finally:
            d.quit()
    finally:
        st.check(srv.stop() == 0, "exit status after SIGTERM")
    print("serve_page_test: %d failure(s)" % len(st.FAILS))
    return 1 if st.FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
