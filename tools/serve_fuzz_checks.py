"""schemathesis hooks for tools/serve-fuzz.sh: every error answer of dicycle serve is
the documented body {"error": {"kind", "key", "message"}} (docs/serve.md, "Errors"), and
the requests made are counted (the run must make at least 2,000)."""

import json
import os

import schemathesis

KINDS = {"bad_input", "limit", "failure"}
COUNT = os.environ.get("SERVE_FUZZ_COUNT", "target/serve-fuzz.count")


@schemathesis.check
def error_body(ctx, response, case):
    with open(COUNT, "a") as f:
        f.write(f"{response.status_code}\n")
    if response.status_code < 400:
        return None
    try:
        body = json.loads(response.content)
    except ValueError:
        raise AssertionError(f"{response.status_code} without a JSON body: {response.content[:200]!r}")
    err = body.get("error") if isinstance(body, dict) else None
    assert isinstance(err, dict), f"no error object: {body}"
    assert err.get("kind") in KINDS, f"kind: {err}"
    assert isinstance(err.get("key"), str) and err["key"], f"key: {err}"
    assert isinstance(err.get("message"), str) and err["message"], f"message: {err}"
    if response.status_code >= 500:
        assert err["kind"] == "failure" and err["key"] != "server", f"a panic or unhandled error: {err}"
    return None
