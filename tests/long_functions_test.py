#!/usr/bin/env python3
"""ctest long_functions.finds_planted_functions: scripts/long_functions on a small planted tree
must find each long function with its length and first line (braces in strings, raw strings,
characters and comments not counted; a constructor's brace-initialised members part of its head;
lambdas and blocks part of their function), mark the one with a "Long:" reason as justified, and
fail --check on the unjustified ones only."""
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "long_functions"

BODY = "\n".join(f"  x += {i};" for i in range(90))
PLANTED = f'''#include <string>
namespace a {{
namespace {{
struct S {{
  S(int v) : v_(v), w_{{v}} {{
{BODY}
  }}
  int v_, w_;
  int Get() const {{ return v_; }}
}};
}}  // namespace

int Braces(int x) {{
  const char* s = "}} {{ }}";
  const char* r = R"raw(}} }} {{)raw";
  char c = '}}';
  auto f = [&](int y) {{ return y + 1; }};
  // }} in a comment
{BODY}
  return f(x);
}}

// Long: one table of cases; split, it would scatter.
// (a second comment line)
template <typename T>
T Justified(T x) noexcept {{
{BODY}
  return x;
}}

int Short(int x) {{
  if (x) {{
  }}
  return x;
}}
}}  // namespace a
'''


def run(tree, *args):
    r = subprocess.run([sys.executable, str(SCRIPT), *args, str(tree)], capture_output=True, text=True)
    return r.returncode, r.stdout


def main():
    ok = True

    def expect(what, cond, out):
        nonlocal ok
        print(("ok   " if cond else "FAIL ") + what + ("" if cond else ":\n" + out))
        ok &= cond

    with tempfile.TemporaryDirectory() as tmp:
        tree = pathlib.Path(tmp)
        (tree / "src" / "a").mkdir(parents=True)
        (tree / "include").mkdir()
        (tree / "src" / "a" / "x.cc").write_text(PLANTED)
        code, out = run(tree)
        rows = [line.split() for line in out.strip().splitlines()]
        expect("lists the three long functions, longest first",
               [r[2] for r in rows] == ["Braces", "Justified", "S"], out)
        expect("Braces: 98 lines from line 102 (literal and comment braces skipped)",
               ["98", "src/a/x.cc:102", "Braces"] in [r[:3] for r in rows], out)
        expect("S: the constructor with a brace-initialised member, 92 lines from line 5",
               ["92", "src/a/x.cc:5", "S"] in [r[:3] for r in rows], out)
        expect("Justified: its head's template line starts it, the Long: comment above marks it",
               ["94", "src/a/x.cc:203", "Justified", "justified"] in rows, out)
        expect("Short is not listed", "Short" not in out, out)
        expect("a Long: reason only counts right above its function",
               [r for r in rows if r[2] == "Braces"][0][-1] != "justified", out)
        code, out = run(tree, "--check")
        expect("--check fails on the unjustified ones", code == 1, out)
        (tree / "src" / "a" / "x.cc").write_text(PLANTED.replace("int Braces", "// Long: planted.\nint Braces")
                                                 .replace("  S(int v)", "  // Long: planted.\n  S(int v)"))
        code, out = run(tree, "--check")
        expect("--check passes once each has its reason", code == 0, out)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
