#!/usr/bin/python3
"""plots/report.py on hand-made input: strict about malformed input (exit 2, the message names the
key), tolerant of absent optional sections ("not in this campaign"), the worst-run rule.
Fixture: tests/plots/fixtures/campaign/campaign.json (docs/report.md, "Input")."""
import contextlib
import io
import json
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "plots"))
import report  # noqa: E402

FIXTURE = os.path.join(HERE, "fixtures", "campaign", "campaign.json")
HW, IS = "highway (linearized_gaussian)", "intersection (linearized_gaussian)"  # section labels


def summary(scenario, method, seed, j, collisions=0, violations=0, **extra):
    s = {"scenario": scenario, "method": method, "seed": seed, "size_law": "linearized_gaussian", "j_sim": j,
         "collisions": collisions, "safety_violations": violations}
    s.update(extra)
    return s


class ReportInput(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        with open(FIXTURE) as f:
            self.campaign = json.load(f)

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, campaign=None, runs=None, raw=None):
        with open(os.path.join(self.dir, "campaign.json"), "w") as f:
            f.write(raw if raw is not None else json.dumps(campaign or self.campaign))
        if runs is not None:
            with open(os.path.join(self.dir, "runs.jsonl"), "w") as f:
                f.write("".join(r if isinstance(r, str) else json.dumps(r) + "\n" for r in runs))

    def run_report(self):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = report.main([self.dir, "--no-worst"])
        page = None
        if rc == 0:
            with open(os.path.join(self.dir, "report.html")) as f:
                page = f.read()
        return rc, err.getvalue(), page

    def assert_refused(self, needle):
        rc, err, _ = self.run_report()
        self.assertEqual(rc, 2, err)
        self.assertIn(needle, err)

    def test_missing_required_key_is_named_with_its_place(self):
        del self.campaign["scenarios"][0]["methods"][1]["j_sim"]["ci95"]
        self.write()
        self.assert_refused("campaign.json: scenarios[0].methods[1].j_sim: key 'ci95': missing")

    def test_wrong_type_names_key_and_value(self):
        self.campaign["scenarios"][1]["methods"][0]["collision_rate"]["value"] = "high"
        self.write()
        self.assert_refused("scenarios[1].methods[0].collision_rate: key 'value': expected a number, got \"high\"")

    def test_rate_out_of_range(self):
        self.campaign["scenarios"][0]["methods"][0]["violation_rate"]["value"] = 1.5
        self.write()
        self.assert_refused("violation_rate: key 'value': value 1.5 is out of range [0.0, 1.0]")

    def test_interval_with_lo_above_hi(self):
        self.campaign["scenarios"][0]["methods"][2]["j_sim"]["ci95"] = [900.0, 100.0]
        self.write()
        self.assert_refused("scenarios[0].methods[2].j_sim: key 'ci95': interval [900.0, 100.0] has lo > hi")

    def test_paired_difference_against_an_unknown_method(self):
        self.campaign["scenarios"][0]["methods"][0]["paired_vs"]["probabilty"] = {"mean_diff": 1.0, "ci95": [0, 2]}
        self.write()
        self.assert_refused("key 'paired_vs.probabilty': no such method in this scenario")

    def test_risk_audit_bin_without_observed(self):
        del self.campaign["scenarios"][0]["methods"][0]["risk_audit"][2]["observed_outside"]
        self.write()
        self.assert_refused("scenarios[0].methods[0].risk_audit[2]: key 'observed_outside': missing")

    def test_risk_audit_bin_with_more_outside_than_constraints(self):
        self.campaign["scenarios"][0]["methods"][1]["risk_audit"][0]["outside"] = 99
        self.write()
        self.assert_refused("risk_audit[0]: key 'outside': 99 outside of 36 constraints")

    def test_claim_holding_more_often_than_tried(self):
        self.campaign["scenarios"][0]["claims"][0]["holds"] = 3
        self.write()
        self.assert_refused("campaign.json: scenarios[0].claims[0]: key 'holds': 3 > of = 2")

    def test_null_estimates_are_accepted_as_no_estimate(self):
        m = self.campaign["scenarios"][1]["methods"][0]
        m["runs"], m["j_sim"] = 0, {"mean": None, "median": None, "ci95": [None, None]}
        self.campaign["scenarios"][0]["methods"][0]["paired_vs"]["tightening"] = \
            {"mean_diff": None, "ci95": [None, None], "pairs": 0}
        self.write()
        rc, err, page = self.run_report()
        self.assertEqual(rc, 0, err)
        self.assertIn("<td>inverse_plausibility − tightening</td><td>0</td><td>n/a</td><td>[n/a, n/a]</td><td>n/a</td>",
                      page)

    def test_malformed_json_gives_the_line(self):
        self.write(raw='{"scenarios": [\n  {"scenario": "highway",\n  oops}]}')
        self.assert_refused("campaign.json:3: malformed JSON")

    def test_missing_campaign_json(self):
        rc, err, _ = self.run_report()
        self.assertEqual(rc, 2)
        self.assertIn("campaign.json: cannot open", err)

    def test_malformed_runs_line_names_line_and_key(self):
        self.write(runs=[summary("highway", "tightening", 1, 1111.4), summary("highway", "tightening", "two", 5.0)])
        self.assert_refused("runs.jsonl:2: key 'seed': expected an integer >= 0, got \"two\"")

    def test_absent_optional_sections_are_said(self):
        self.write()  # intersection has no paired_vs, risk_audit, criticality; no runs.jsonl at all
        rc, err, page = self.run_report()
        self.assertEqual(rc, 0, err)
        inter = page[page.index("<h2>intersection (linearized_gaussian)</h2>"):]
        for what in ("paired differences (paired_vs)", "risk audit (risk_audit)", "criticality measures", "claims",
                     "per-run J_sim (runs.jsonl)", "per-run summaries (runs.jsonl), needed to find the worst run"):
            self.assertIn(f"{what}: not in this campaign", inter)
        self.assertIn("runs.jsonl not in this campaign", page)
        self.assertIn("no audited constraint for most_likely", page)  # highway: its bins are all empty
        self.assertIn(f"alt='{HW} calibration'", page)
        self.assertIn(f"alt='{HW} paired differences'", page)
        self.assertIn(f"alt='{IS} J_sim intervals'", page)
        self.assertIn("<td>most_likely violates TP2&#x27;s safety ellipse</td><td>yes</td><td>2 of 2</td>", page)
        self.assertIn("<tr><td>solve_ms.p99</td>", page)  # further figures of the campaign, one row each

    def test_criticality_distributions_from_runs(self):
        crit = {"min_ttc_s": [1.5, None], "max_required_decel_mps2": [2.0, 0.5]}
        runs = [summary(s["scenario"], m["method"], seed, 700.0 + seed, criticality=crit)
                for s in self.campaign["scenarios"] for m in s["methods"] for seed in (1, 2)]
        self.write(runs=runs)
        rc, err, page = self.run_report()
        self.assertEqual(rc, 0, err)
        self.assertIn(f"alt='{IS} criticality distributions'", page)
        self.assertIn(f"alt='{HW} J_sim box plot'", page)
        runs = [r for r in report.read_runs(os.path.join(self.dir, "runs.jsonl")) if r["scenario"] == "highway"]
        self.assertEqual(report.crit_values(runs, "tightening", "min_ttc_s"), [1.5, 1.5])

    def test_worst_run_is_most_collisions_then_violations_then_cost(self):
        runs = [summary("h", "m", 1, 9000.0), summary("h", "m", 2, 100.0, violations=3),
                summary("h", "m", 3, 50.0, violations=3), summary("h", "m", 4, 10.0, collisions=1)]
        runs = [dict(r, criticality={}, scenario_file=None, line=0) for r in runs]
        self.assertEqual(report.worst_run(runs, "h", "m")["seed"], 4)
        self.assertEqual(report.worst_run(runs[:3], "h", "m")["seed"], 2)
        self.assertEqual(report.worst_run(runs[:1] + [dict(runs[0], seed=5, j_sim=None)], "h", "m")["seed"], 5)
        self.assertIsNone(report.worst_run(runs, "h", "other"))

    def test_fixture_itself_is_valid(self):
        scenarios = report.read_campaign(FIXTURE)
        self.assertEqual([s["scenario"] for s in scenarios], ["highway", "intersection"])
        for s in scenarios:
            for m in s["methods"]:
                lo, hi = m["j_sim"]["ci95"]
                self.assertLessEqual(lo, m["j_sim"]["mean"])
                self.assertLessEqual(m["j_sim"]["mean"], hi)


if __name__ == "__main__":
    unittest.main(verbosity=2)
