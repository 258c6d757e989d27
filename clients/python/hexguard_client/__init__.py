"""A small client for the hexguard service, on the standard library alone.

    from hexguard_client import Client
    hg = Client("http://127.0.0.1:8080")
    report = hg.check_file("export.csv", platform="flight-simulator", axes="aerospace")
    print(report["verdict"], report["summary"])

Every call answers the service's JSON as dicts (the shapes are openapi/openapi.json's); a
4xx or 5xx raises `HexguardError` with the RFC 9457 problem, whose `errors` name the field.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.parse
import urllib.request
import uuid
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Tuple, Union

__all__ = ["Client", "HexguardError"]

Json = Dict[str, Any]
PathLike = Union[str, "os.PathLike[str]"]

#: Job and screening states that do not change any more.
FINAL = ("done", "failed", "cancelled")


class HexguardError(Exception):
    """A problem the service answered (4xx or 5xx), or no answer at all (status 0)."""

    def __init__(self, status: int, problem: Json):
        self.status = status
        self.problem = problem
        detail = problem.get("detail") or problem.get("title") or "no answer"
        fields = ", ".join(f"{e.get('field')}: {e.get('reason')}" for e in problem.get("errors", []))
        super().__init__(f"HTTP {status}: {detail}" + (f" ({fields})" if fields else ""))


class Client:
    """Calls to one hexguard service, with a bearer token or none."""

    def __init__(self, base_url: str = "http://127.0.0.1:8080", token: Optional[str] = None,
                 timeout_s: float = 60.0):
        self.base_url = base_url.rstrip("/")
        self.token = token
        self.timeout_s = timeout_s

    # -- checks ---------------------------------------------------------------------------

    def check(self, request: Mapping[str, Any]) -> Json:
        """`POST /v1/check` with a JSON check (platform, trajectory, options, dynamics)."""
        return self._json("POST", "/v1/check", body=request)

    def check_file(self, path: PathLike, platform: str, **options: Any) -> Json:
        """A console export (CSV, or a JSON trajectory) checked with its options as the
        query: `axes="aerospace"`, `payload=`, `record=True`, `label=`, ..."""
        query = {"platform": platform, **options}
        with open(path, "rb") as f:
            data = f.read()
        return self._json("POST", "/v1/check", raw=(data, "text/csv"), query=query)

    # -- jobs -----------------------------------------------------------------------------

    def submit(self, request: Mapping[str, Any]) -> Json:
        """`POST /v1/checks`: the check as a job; its state (`id`, `state`)."""
        return self._json("POST", "/v1/checks", body=request)

    def submit_file(self, path: PathLike, platform: str, **options: Any) -> Json:
        """A console export as a job, its options as the query."""
        with open(path, "rb") as f:
            data = f.read()
        query = {"platform": platform, **options}
        return self._json("POST", "/v1/checks", raw=(data, "text/csv"), query=query)

    def job(self, job_id: str) -> Json:
        """A job's state (with its report when done), or a record."""
        return self._json("GET", f"/v1/checks/{_quote(job_id)}")

    def wait(self, job_id: str, timeout_s: float = 600.0, poll_s: float = 0.25) -> Json:
        """Poll a job until it is done, failed or cancelled; its final state."""
        return self._until_final(lambda: self.job(job_id), timeout_s, poll_s)

    def cancel(self, job_id: str) -> Json:
        return self._json("DELETE", f"/v1/checks/{_quote(job_id)}")

    # -- screenings -----------------------------------------------------------------------

    def screen(self, paths: Iterable[PathLike], platform: str, payload: Optional[str] = None,
               options: Optional[Mapping[str, Any]] = None) -> Json:
        """`POST /v1/screenings`: every file as a `trajectory` part, on one platform with
        shared options; the screening's state (`id`, `counts`, `files`)."""
        parts: List[Tuple[str, Optional[str], bytes]] = [("platform", None, platform.encode())]
        if payload is not None:
            parts.append(("payload", None, payload.encode()))
        if options:
            parts.append(("options", None, json.dumps(dict(options)).encode()))
        for p in paths:
            with open(p, "rb") as f:
                parts.append(("trajectory", os.path.basename(os.fspath(p)), f.read()))
        body, content_type = _multipart(parts)
        return self._json("POST", "/v1/screenings", raw=(body, content_type))

    def screening(self, screening_id: str) -> Json:
        """Counts and every file's state, replica, job and (once final) summary row."""
        return self._json("GET", f"/v1/screenings/{_quote(screening_id)}")

    def wait_screening(self, screening_id: str, timeout_s: float = 3600.0,
                       poll_s: float = 0.5) -> Json:
        """Poll a screening until every file is final (`done` or `cancelled`)."""
        return self._until_final(lambda: self.screening(screening_id), timeout_s, poll_s)

    def screening_summary(self, screening_id: str, kind: str = "csv") -> str:
        """A final screening's summary: `csv` or `junit` (XML) text."""
        media = {"csv": "text/csv", "junit": "application/junit+xml"}[kind]
        return self._text("GET", f"/v1/screenings/{_quote(screening_id)}", accept=media)

    def rerun_screening(self, screening_id: str, change: Optional[Mapping[str, Any]] = None) -> Json:
        """`POST /v1/screenings/{id}/rerun`: the same files in a new screening, each on what
        its request names now (a name: its latest revision), or on `change`'s `platform` and
        `payload` (`None`: no payload). A file whose basis (build and revisions) did not
        change keeps its result (`reused_from` names the job it came from)."""
        body = dict(change) if change is not None else None
        return self._json("POST", f"/v1/screenings/{_quote(screening_id)}/rerun", body=body)

    def cancel_screening(self, screening_id: str) -> Json:
        return self._json("DELETE", f"/v1/screenings/{_quote(screening_id)}")

    # -- registry and records -------------------------------------------------------------

    def platforms(self) -> List[Json]:
        """The built-in and registered platforms."""
        platforms: List[Json] = self._json("GET", "/v1/platforms")
        return platforms

    def platform(self, name: str, revision: Optional[int] = None) -> Json:
        query = {"revision": revision} if revision is not None else None
        return self._json("GET", f"/v1/platforms/{_quote(name)}", query=query)

    def put_platform(self, name: str, description: Mapping[str, Any]) -> Json:
        """Register a platform description: a new revision, or the same one if unchanged."""
        return self._json("PUT", f"/v1/platforms/{_quote(name)}", body=description)

    def put_payload(self, name: str, description: Mapping[str, Any]) -> Json:
        return self._json("PUT", f"/v1/payloads/{_quote(name)}", body=description)

    def records(self, page_size: int = 100, **filters: Any) -> Iterator[Json]:
        """Every record that `filters` select (platform, verdict, since, until, label,
        trajectory_sha256), newest first, fetched a page at a time."""
        cursor: Optional[str] = None
        while True:
            query = {"limit": page_size, **filters, **({"cursor": cursor} if cursor else {})}
            page = self._json("GET", "/v1/checks", query=query)
            yield from page["records"]
            cursor = page.get("next")
            if not cursor:
                return

    # -- plumbing -------------------------------------------------------------------------

    def _until_final(self, get: Any, timeout_s: float, poll_s: float) -> Json:
        end = time.monotonic() + timeout_s
        while True:
            state = get()
            if state.get("state") in FINAL:
                return state
            if time.monotonic() > end:
                raise TimeoutError(f"still {state.get('state')} after {timeout_s} s")
            time.sleep(poll_s)

    def _json(self, method: str, path: str, body: Any = None,
              raw: Optional[Tuple[bytes, str]] = None, query: Optional[Mapping[str, Any]] = None) -> Any:
        text = self._text(method, path, body=body, raw=raw, query=query, accept="application/json")
        return json.loads(text) if text else None

    def _text(self, method: str, path: str, body: Any = None,
              raw: Optional[Tuple[bytes, str]] = None, query: Optional[Mapping[str, Any]] = None,
              accept: str = "application/json") -> str:
        url = self.base_url + path
        if query:
            url += "?" + urllib.parse.urlencode({k: _query_value(v) for k, v in query.items()})
        headers = {"accept": accept}
        data = None
        if body is not None:
            data, headers["content-type"] = json.dumps(body).encode(), "application/json"
        elif raw is not None:
            data, headers["content-type"] = raw
        if self.token:
            headers["authorization"] = f"Bearer {self.token}"
        req = urllib.request.Request(url, data=data, method=method, headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout_s) as res:
                return res.read().decode("utf-8")
        except urllib.error.HTTPError as e:
            text = e.read().decode("utf-8", "replace")
            try:
                problem = json.loads(text)
            except ValueError:
                problem = {"detail": text}
            raise HexguardError(e.code, problem) from None
        except urllib.error.URLError as e:
            raise HexguardError(0, {"detail": f"no answer from {self.base_url}: {e.reason}"}) from None


def _quote(segment: str) -> str:
    return urllib.parse.quote(segment, safe="@")


def _query_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _multipart(parts: List[Tuple[str, Optional[str], bytes]]) -> Tuple[bytes, str]:
    """A multipart/form-data body of (name, file name or None, content) parts."""
    boundary = uuid.uuid4().hex
    out = bytearray()
    for name, file_name, content in parts:
        out += f"--{boundary}\r\n".encode()
        disposition = f'form-data; name="{name}"'
        if file_name is not None:
            safe = file_name.replace('"', "%22").replace("\r", "").replace("\n", "")
            disposition += f'; filename="{safe}"'
        out += f"Content-Disposition: {disposition}\r\n\r\n".encode()
        out += content + b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return bytes(out), f"multipart/form-data; boundary={boundary}"
