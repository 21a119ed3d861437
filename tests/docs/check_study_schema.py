#!/usr/bin/python3
"""ctest docs.study_schema: schema/study.schema.json and the study reader agree.

  check_study_schema.py SCARATUNE_CLI [--schema PATH]

1. Every JSON study under studies/, data/, bench/, tests/docs/good_studies/ and every complete study
   in a ```json block of README.md and docs/ is valid under the schema and for `scaratune validate`,
   and so is its `scaratune resolve` output (the study with every default written out).
2. Every file of tests/docs/bad_studies/ is rejected by the schema and by `scaratune validate`
   (exit 2).
3. Every key the readers accept (the key lists of JsonReader::CheckObject calls in the sources of
   src/study/, and the pagmo option table with its ranges) is a property of the schema, with the same
   range for the pagmo options. The resolve outputs of 1. (defaults written out) and the files of
   tests/docs/good_studies/ (every optional field) reach the schema's closed objects, so a field
   the reader writes or takes and the schema lacks fails there too.

--schema checks another schema file (to see a planted omission fail).
"""
import glob
import json
import os
import re
import subprocess
import sys

import jsonschema

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
failures = []
passed = 0


def check(ok, message):
    global passed
    if ok:
        passed += 1
    else:
        failures.append(message)


def rel(p):
    return os.path.relpath(p, ROOT)


def study_files():
    files = []
    for top in ("studies", "data", "bench", os.path.join("tests", "docs", "good_studies")):
        for f in sorted(glob.glob(os.path.join(ROOT, top, "**", "*.json"), recursive=True)):
            try:
                with open(f) as fh:
                    doc = json.load(fh)
            except ValueError:
                continue
            if isinstance(doc, dict) and "scenarios" in doc:  # a study, not a regression or measurement file
                files.append((rel(f), doc, f))
    return files


def doc_blocks(tmp):
    """Complete studies in ```json blocks of README.md and docs/**/*.md, written to tmp/."""
    out = []
    pages = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True))
    for page in pages:
        with open(page) as f:
            text = f.read()
        for i, block in enumerate(re.findall(r"```json\n(.*?)```", text, re.S)):
            try:
                doc = json.loads(block)
            except ValueError:
                continue  # a fragment (one block of a study), not a whole study
            if not (isinstance(doc, dict) and "scenarios" in doc and "controllers" in doc):
                continue
            name = "%s_%d.json" % (rel(page).replace("/", "_").replace(".md", ""), i)
            path = os.path.join(tmp, name)
            with open(path, "w") as f:
                json.dump(doc, f)
            out.append(("%s, json block %d" % (rel(page), i + 1), doc, path))
    return out


def errors(validator, doc):
    return ["%s: %s" % ("/" + "/".join(str(p) for p in e.absolute_path), e.message[:300])
            for e in validator.iter_errors(doc)]


def run(cli, *args):
    return subprocess.run([cli] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=120)


def property_names(node, out):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "properties" and isinstance(v, dict):
                out.update(v.keys())
            property_names(v, out)
    elif isinstance(node, list):
        for v in node:
            property_names(v, out)
    return out


def reader_keys():
    """Keys of every CheckObject(j, p, {...}) list and `keys{...}` set of the study readers."""
    keys = {}
    for f in study_reader_sources():
        with open(f) as fh:
            text = fh.read()
        for m in re.finditer(r"CheckObject\([^{;]*\{([^}]*)\}|std::set<std::string> keys\{([^}]*)\}", text):
            for k in re.findall(r'"([A-Za-z_0-9]+)"', m.group(1) or m.group(2)):
                keys.setdefault(k, rel(f))
        for m in re.finditer(r'PagmoAlgorithm::k\w+, "([a-z_]+)", \{', text):
            keys.setdefault(m.group(1), rel(f))
    return keys


def study_reader_sources():
    """The study readers: every source of src/study/ (the module of the study's types and readers,
    docs/development/layout.md), and any src/**/spec*.cc elsewhere."""
    out = []
    for f in sorted(glob.glob(os.path.join(ROOT, "src", "**", "*.cc"), recursive=True)):
        parts = os.path.relpath(f, os.path.join(ROOT, "src")).split(os.sep)
        if parts[0] == "study" or parts[-1].startswith("spec"):
            out.append(f)
    return out


def pagmo_table():
    """(algorithm, option, integer, lower, upper) rows of kOptions in the pagmo option reader."""
    names = {}
    rows = []
    for f in study_reader_sources():
        with open(f) as fh:
            text = fh.read()
        for m in re.finditer(r'\{PagmoAlgorithm::(k\w+), "([a-z0-9_]+)"\}', text):
            names[m.group(1)] = m.group(2)
        for m in re.finditer(r'\{PagmoAlgorithm::(k\w+), \{"(\w+)", (true|false), ([^,]+), ([^}]+)\}\}', text):
            def value(s):
                s = s.strip()
                return {"kInf": float("inf"), "-kInf": float("-inf")}.get(s, None) if "Inf" in s else float(s)
            rows.append((m.group(1), m.group(2), m.group(3) == "true", value(m.group(4)), value(m.group(5))))
    return [(names.get(a, a), o, i, lo, hi) for a, o, i, lo, hi in rows]


def main(argv):
    if not argv:
        sys.stderr.write(__doc__)
        return 2
    cli = argv[0]
    schema_path = os.path.join(ROOT, "schema", "study.schema.json")
    if len(argv) == 3 and argv[1] == "--schema":
        schema_path = argv[2]
    with open(schema_path) as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    tmp = os.environ.get("TMPDIR_DOCS_TEST") or "/tmp/scaratune_docs_test_%d" % os.getpid()
    os.makedirs(tmp, exist_ok=True)

    # 1. Shipped studies, doc examples, and their resolve outputs.
    studies = study_files() + doc_blocks(tmp)
    check(len(studies) >= 20, "expected the shipped studies, found %d" % len(studies))
    for name, doc, path in studies:
        e = errors(validator, doc)
        check(not e, "%s: rejected by the schema: %s" % (name, "; ".join(e[:3])))
        v = run(cli, "validate", path)
        check(v.returncode == 0, "%s: scaratune validate exited %d: %s" % (name, v.returncode, v.stderr.strip()))
        r = run(cli, "resolve", path)
        if r.returncode != 0:
            check(False, "%s: scaratune resolve exited %d: %s" % (name, r.returncode, r.stderr.strip()))
            continue
        resolved = json.loads(r.stdout)
        e = errors(validator, resolved)
        check(not e, "%s: its resolve output is rejected by the schema (a field the reader writes that the schema "
                     "lacks?): %s" % (name, "; ".join(e[:3])))

    # 2. Planted bad files: rejected by both.
    bad = sorted(glob.glob(os.path.join(ROOT, "tests", "docs", "bad_studies", "*.json")))
    check(len(bad) >= 5, "expected planted bad studies in tests/docs/bad_studies/")
    for path in bad:
        with open(path) as f:
            doc = json.load(f)
        check(bool(errors(validator, doc)), "%s: the schema accepts a study the reader must reject" % rel(path))
        v = run(cli, "validate", path)
        check(v.returncode == 2, "%s: scaratune validate exited %d, expected 2" % (rel(path), v.returncode))

    # 3. Every key the readers take is in the schema; the pagmo options with their ranges.
    known = property_names(schema, set())
    keys = reader_keys()
    check(len(keys) > 60, "found only %d reader keys: has the CheckObject pattern changed?" % len(keys))
    for k, where in sorted(keys.items()):
        check(k in known, "the reader (%s) takes key \"%s\", which schema/study.schema.json does not have" % (where, k))
    table = pagmo_table()
    check(len(table) > 30, "found only %d pagmo option rows: has kOptions changed?" % len(table))
    pagmo = schema["$defs"].get("pagmo_optimizer", {})
    rules = {}
    for r in pagmo.get("allOf", []):
        algorithm = r.get("if", {}).get("properties", {}).get("algorithm", {}).get("const")
        if algorithm and "properties" in r.get("then", {}):
            for option, rule in r["then"]["properties"].items():
                if option != "population":
                    rules.setdefault(algorithm, {})[option] = rule
    for algorithm, option, integer, lo, hi in table:
        s = rules.get(algorithm, {}).get(option)
        if s is None or s == {"type": "null"}:
            check(False, "pagmo %s option %s: not in the schema's rule for %s" % (algorithm, option, algorithm))
            continue
        want_type = ["integer" if integer else "number", "null"]
        got = (s.get("type"), s.get("minimum", float("-inf")), s.get("maximum", float("inf")))
        check(got == (want_type, lo, hi), "pagmo %s option %s: reader %s [%s, %s], schema %s [%s, %s]" %
              (algorithm, option, want_type[0], lo, hi, got[0], got[1], got[2]))

    for f in failures:
        print("FAIL: " + f)
    print("%d passed, %d failed" % (passed, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
