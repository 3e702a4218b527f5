"""Every fuzzed file of OpenEXR's Damaged/ set must end in InputError or a clean read.

The files run through probe_exr and read_exr in a child process (so a crash
in a C++ library cannot take the test run down) with a 2 GiB address-space
limit and a timeout. All files go through ONE child that prints a result line
per file; only if that child dies are the files it did not report rerun one
child per file, to name the culprit.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

TIMEOUT_S = 30
RLIMIT_BYTES = 2 * 1024**3

_CHILD = textwrap.dedent(
    r"""
    import json, resource, sys
    resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
    from npr_comp.errors import InputError
    from npr_comp.io.exr import probe_exr, read_exr
    for path in sys.argv[1:]:
        print(json.dumps({{"file": path, "status": "start"}}), flush=True)
        try:
            info = probe_exr(path)
            read_exr(path, info=info)
            result = {{"status": "read"}}
        except InputError as e:
            result = {{"status": "InputError", "message": str(e)}}
        except MemoryError:
            result = {{"status": "MemoryError"}}
        except Exception as e:
            result = {{"status": "other", "message": f"{{type(e).__name__}}: {{e}}"}}
        result["file"] = path
        print(json.dumps(result), flush=True)
    """
).format(limit=RLIMIT_BYTES)


def _run(files: list[str], timeout: float) -> tuple[dict[str, dict], str | None]:
    """Results per file, and a description of how the child died (or None)."""
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, *files],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        out, died = proc.stdout, None if proc.returncode == 0 else f"exit status {proc.returncode}"
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        died = f"timeout after {timeout} s"
    results: dict[str, dict] = {}
    for line in out.splitlines():
        if line.startswith("{"):
            rec = json.loads(line)
            if rec["status"] == "start":
                results.setdefault(rec["file"], rec)
            else:
                results[rec["file"]] = rec
    return results, died


def test_damaged_files_fail_cleanly(shared_data):
    files = sorted(str(p) for p in (shared_data / "Damaged").iterdir() if p.is_file() and p.suffix != ".rst")
    assert len(files) > 40
    results, died = _run(files, TIMEOUT_S * 2)
    problems = []
    if died:
        # find the culprit(s): rerun every unfinished file alone
        for f in files:
            if results.get(f, {}).get("status", "start") == "start":
                one, one_died = _run([f], TIMEOUT_S)
                results[f] = one.get(f, {"status": "start"})
                if one_died:
                    results[f] = {"status": "crash", "message": one_died}
    for f in files:
        rec = results.get(f, {"status": "missing"})
        if rec["status"] == "InputError":
            msg = rec["message"]
            if "\n" in msg or not msg.startswith(f + ": "):
                problems.append(f"{f}: badly formed message {msg!r}")
        elif rec["status"] != "read":
            problems.append(f"{f}: {rec['status']} {rec.get('message', '')}")
    assert not problems, "\n".join(problems)
    assert sum(r["status"] == "InputError" for r in results.values()) > 40
