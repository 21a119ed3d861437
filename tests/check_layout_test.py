#!/usr/bin/env python3
"""ctest layout.check_rejects_planted_faults: scripts/check_layout on copies of the tree with
one planted fault each (an upward include, a file outside a module, MPI outside the seam, a
missing module order in the layout page) must fail naming the fault; the tree as it is passes."""
import pathlib
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
CHECK = ROOT / "scripts" / "check_layout"


def run(tree):
    r = subprocess.run([sys.executable, str(CHECK), str(tree)], capture_output=True, text=True)
    return r.returncode, r.stdout


def copy_tree(dst):
    for d in ("include", "src", "python", "docs"):
        shutil.copytree(ROOT / d, dst / d)


def plant(name, edit, expected):
    with tempfile.TemporaryDirectory() as tmp:
        tree = pathlib.Path(tmp)
        copy_tree(tree)
        edit(tree)
        code, out = run(tree)
        if code != 1 or expected not in out:
            print(f"FAIL {name}: exit {code}, output:\n{out}")
            return False
        print(f"ok   {name}: {out.strip().splitlines()[0]}")
        return True


def append(path, text):
    with open(path, "a", encoding="utf-8") as f:
        f.write(text)


def main():
    code, out = run(ROOT)
    ok = code == 0
    print(("ok  " if ok else "FAIL") + " the tree as it is" + ("" if ok else ":\n" + out))
    ok &= plant("upward include", lambda t: append(t / "include/scaratune/core/scalar.h",
                                                    '\n#include "scaratune/outputs/report.h"\n'),
                'core/ includes "scaratune/outputs/report.h", a floor above it')
    ok &= plant("private upward include", lambda t: append(t / "src/model/model.cc", '\n#include "study/spec_blocks.h"\n'),
                'model/ includes "study/spec_blocks.h", a floor above it')
    ok &= plant("private header in a public one", lambda t: append(t / "include/scaratune/study/spec.h",
                                                                    '\n#include "core/json_reader.h"\n'),
                'a public header includes the private "core/json_reader.h"')
    ok &= plant("file outside a module", lambda t: (t / "src/loose.cc").write_text("int x;\n"),
                "src/loose.cc: not in a module folder")
    ok &= plant("MPI outside the seam", lambda t: append(t / "src/evaluation/executor.cc", "\n#include <mpi.h>\n"),
                "<mpi.h> belongs in src/evaluation/cluster_mpi.cc only")
    ok &= plant("NLopt in the reader", lambda t: append(t / "src/study/spec.cc", "\n#include <nlopt.h>\n"),
                "<nlopt.h> belongs in search only")
    ok &= plant("layout page without the order",
                lambda t: (t / "docs/development/layout.md").write_text("# layout\n"),
                "does not state the module order")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
