"""`ipu bench --quick`: every benchmark in small, the report as JSON and as the tables
of docs/benchmarks.md, the machine named (a slow check: it compiles box stacking twice
in fresh processes)."""

import json

import pytest

from ipu.cli.main import main


@pytest.mark.slow
def test_the_quick_bench_writes_its_report(tmp_path, shared_cache, monkeypatch, capsys):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    report, tables = tmp_path / "bench.json", tmp_path / "bench.md"
    assert main(["bench", "--quick", "--runs", "1", "--json", str(report),
                 "-o", str(tables)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads(report.read_text())
    assert "cores" in doc["machine"] and doc["runs"] == 1
    assert doc["compile"]["cold_s"] > doc["compile"]["warm_s"] > 0
    assert doc["step"]["ratio"] > 10                # compiled steps beat the interpreter
    rows = {r["boxes"]: r for r in doc["planning"]}
    assert set(rows) == {2, 3} and all(r["gap_pct"] == 0.0 for r in rows.values())
    tiger = doc["pomdp"][0]
    assert tiger["task"] == "Tiger"
    assert tiger["hsvi_lower"] <= 19.3715 <= tiger["hsvi_upper"]     # the optimum, bracketed
    assert tables.read_text() == printed and "| 3 | " in printed


def test_an_unwritable_report_is_refused_before_any_work(tmp_path, capsys):
    assert main(["bench", "--json", str(tmp_path / "missing" / "b.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_only_some_parts(capsys):
    assert main(["bench", "--only", "nonsense"]) == 2
    assert "name some of compile, step, planning, pomdp" in capsys.readouterr().err
