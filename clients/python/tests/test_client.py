"""The client against the real service: `hexguard serve` started on a free loopback port
with an in-memory database (HEXGUARD_BINARY names the binary; default: the release build
of the repository). Run: python3 -m unittest discover -s clients/python/tests
"""

import csv
import io
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

from hexguard_client import Client, HexguardError  # noqa: E402

BINARY = os.environ.get("HEXGUARD_BINARY", os.path.join(REPO, "target", "release", "hexguard"))
CONSOLE = os.path.join(REPO, "examples", "console")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not os.path.exists(BINARY):
            why = f"no hexguard binary at {BINARY}: build it or set HEXGUARD_BINARY"
            if os.environ.get("HEXGUARD_TEST_PYTHON_CLIENT") == "1":
                raise RuntimeError(why)  # CI asked for these tests: never a skip there
            raise unittest.SkipTest(why)
        port = free_port()
        cls.proc = subprocess.Popen(
            [BINARY, "serve", "--addr", f"127.0.0.1:{port}", "--database", "sqlite::memory:",
             "--cpu-workers", "2"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cls.hg = Client(f"http://127.0.0.1:{port}")
        for _ in range(200):
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                time.sleep(0.05)

    @classmethod
    def tearDownClass(cls):
        cls.proc.terminate()
        cls.proc.wait(timeout=30)

    def test_a_console_export_passes_and_a_hard_landing_fails(self):
        ok = self.hg.check_file(os.path.join(CONSOLE, "1-takeoff-roll.csv"),
                                platform="flight-simulator", axes="aerospace")
        self.assertEqual(ok["verdict"], "pass")
        self.assertEqual(ok["coverage"]["level"], "certified")
        bad = self.hg.check_file(os.path.join(CONSOLE, "3-hard-landing.csv"),
                                 platform="flight-simulator", axes="aerospace", advice=False)
        self.assertEqual(bad["verdict"], "fail")
        self.assertGreater(bad["violation_count"], 0)

    def test_a_bad_request_raises_the_problem_with_its_field(self):
        with self.assertRaises(HexguardError) as caught:
            self.hg.check({"platform": "hexapod-6x3", "trajectory": {"rows": [[0, 0, 0, 0.0, 0, 0, 0], [0, 0, 0, 0.1, 0, 0, 0]]}})
        e = caught.exception
        self.assertEqual(e.status, 422)
        self.assertIn("trajectory", json.dumps(e.problem["errors"]))
        with self.assertRaises(HexguardError) as caught:
            self.hg.platform("no-such-platform")
        self.assertEqual(caught.exception.status, 404)

    def test_a_job_is_waited_for_and_recorded(self):
        job = self.hg.submit_file(os.path.join(CONSOLE, "2-turbulence.csv"), platform="flight-simulator",
                                  axes="aerospace", record=True, label="py-job")
        self.assertIn(job["state"], ("queued", "running", "done"))
        done = self.hg.wait(job["id"], timeout_s=120)
        self.assertEqual(done["state"], "done")
        self.assertEqual(done["report"]["verdict"], "pass")
        records = list(self.hg.records(label="py-job"))
        self.assertEqual(len(records), 1)
        self.assertEqual(records[0]["job_id"], job["id"])

    def test_a_screening_of_the_console_exports_gives_its_junit_and_csv(self):
        files = sorted(os.path.join(CONSOLE, f) for f in os.listdir(CONSOLE) if f.endswith(".csv"))
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as broken:
            broken.write("t,heave\n0,0\n0.01,x\n")
        try:
            s = self.hg.screen(files + [broken.name], platform="flight-simulator",
                               options={"axes": "aerospace"})
        finally:
            os.unlink(broken.name)
        self.assertEqual(s["counts"]["files"], 4)
        final = self.hg.wait_screening(s["id"], timeout_s=120)
        self.assertEqual(final["state"], "done")
        self.assertEqual((final["counts"]["pass"], final["counts"]["fail"], final["counts"]["error"]), (2, 1, 1))
        suite = ET.fromstring(self.hg.screening_summary(s["id"], "junit")).find("testsuite")
        self.assertEqual((suite.get("tests"), suite.get("failures"), suite.get("errors")), ("4", "1", "1"))
        rows = list(csv.DictReader(io.StringIO(self.hg.screening_summary(s["id"], "csv"))))
        self.assertEqual([r["verdict"] for r in rows], ["pass", "pass", "fail", "error"])

    def test_a_registered_platform_gets_revisions(self):
        described = self.hg.platform("flight-simulator")["description"]
        first = self.hg.put_platform("py-bay", described)
        self.assertEqual(first["revision"], 1)
        described["legs"][0]["max_speed_m_s"] = 0.2
        second = self.hg.put_platform("py-bay", described)
        self.assertEqual(second["revision"], 2)
        self.assertEqual(self.hg.platform("py-bay", revision=1)["revision"], 1)
        names = [p["name"] for p in self.hg.platforms()]
        self.assertIn("py-bay", names)

    def test_a_screening_runs_again_after_a_revision(self):
        described = self.hg.platform("flight-simulator")["description"]
        self.hg.put_platform("py-rerun", described)
        takeoff = os.path.join(CONSOLE, "1-takeoff-roll.csv")
        s = self.hg.screen([takeoff], platform="py-rerun", options={"axes": "aerospace"})
        first = self.hg.wait_screening(s["id"], timeout_s=120)
        self.assertEqual(first["counts"]["pass"], 1)
        same = self.hg.wait_screening(self.hg.rerun_screening(s["id"])["id"], timeout_s=120)
        self.assertEqual(same["files"][0]["reused_from"], first["files"][0]["job"])
        described["legs"][0]["max_speed_m_s"] = 0.01
        self.hg.put_platform("py-rerun", described)
        again = self.hg.wait_screening(self.hg.rerun_screening(s["id"])["id"], timeout_s=120)
        self.assertEqual(again["rerun_of"], s["id"])
        self.assertNotIn("reused_from", again["files"][0])
        self.assertEqual(again["files"][0]["row"]["status"], "fail")
        on_preset = self.hg.rerun_screening(s["id"], {"platform": "flight-simulator"})
        self.assertEqual(self.hg.wait_screening(on_preset["id"], timeout_s=120)["counts"]["pass"], 1)


if __name__ == "__main__":
    unittest.main()
