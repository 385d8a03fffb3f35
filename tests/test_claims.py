"""The claims register and the reproduction report: every example has claims, every claim
names a test that exists, and docs/reproduction.md is the report of the claims as they are."""

import ast
from pathlib import Path

import pytest

from flightfaux.apps import claims
from flightfaux.apps.examples.registry import available

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = claims.load_all()


def _functions(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


@pytest.mark.parametrize("example_id", list(available()))
def test_every_example_has_a_claim(example_id):
    assert any(c.source == example_id for c in CLAIMS.values()), f"example {example_id} has no claim"


@pytest.mark.parametrize("claim_id", list(CLAIMS))
def test_the_claims_test_exists(claim_id):
    c = CLAIMS[claim_id]
    path, name = c.test.split("::")
    name = name.split("[")[0]
    assert (ROOT / path).is_file(), f"{claim_id}: no file {path}"
    assert name in _functions(ROOT / path), f"{claim_id}: no test {name} in {path}"


def test_the_report_in_docs_has_every_claim_and_only_these():
    text = (ROOT / "docs" / "reproduction.md").read_text()
    rows = {line.split("|")[1].strip() for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| claim ")}
    assert rows == set(CLAIMS)


def test_a_claim_that_differs_needs_its_reason():
    with pytest.raises(ValueError, match="why"):
        claims.claim("x.0", "2.1", "p. 1", "a claim", str, verdict="differs",
                     test="tests/test_claims.py::test_a_claim_that_differs_needs_its_reason")
    with pytest.raises(ValueError, match="verdict"):
        claims.claim("x.1", "2.1", "p. 1", "a claim", str, verdict="maybe",
                     test="tests/test_claims.py::test_a_claim_that_differs_needs_its_reason")
    assert "x.0" not in claims.CLAIMS and "x.1" not in claims.CLAIMS


def test_the_report_says_what_the_run_found_and_what_broke():
    summaries = {c.source: {} for c in CLAIMS.values()}
    text = claims.report(summaries)
    # every finds() reads the summary: on an empty one each row says it was not measured
    assert text.count("not measured") == len(CLAIMS)
