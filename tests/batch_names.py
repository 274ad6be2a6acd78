#!/usr/bin/python3
"""batch_names.py SOURCE_DIR [--self-test]: names that a batched build (STEREOBS_UNITY_BUILD)
could bind to another file's function.

A batch compiles several .cpp files as one, so a function or constant that file A defines in an
anonymous namespace is visible to the files after it in the batch. Where file B, in A's namespace
or one inside it, calls that name unqualified, B may get A's definition instead of the one it
was written against (a public function of an outer namespace, or an overload), with no error:
stats/comparison.cpp's NormalQuantile(confidence) once took planning.cpp's calls to
stereobs::NormalQuantile(p). A using-directive at namespace scope reaches the later files in
the same way. This check reads each target's files and fails on every such pair,
in any order of the files (batches change as files are added). Types and aliases are left out:
a clash of those does not compile. Files that compile alone (SKIP_UNITY_BUILD_INCLUSION in
src/CMakeLists.txt) are left out too.
"""
import os
import re
import sys

ROOT = os.path.abspath(next((a for a in sys.argv[1:] if not a.startswith("--")),
                            os.path.join(os.path.dirname(__file__), "..")))
KEYWORDS = {"if", "for", "while", "switch", "return", "sizeof", "static_cast", "decltype",
            "operator", "alignas", "noexcept", "const", "template", "typename", "requires",
            "TEST", "TEST_P", "TEST_F", "void", "__attribute__", "static_assert"}


def code_of(path):
    """The file without comments, strings and character literals (their text is not code)."""
    text = open(path, encoding="utf-8").read()
    text = re.sub(r'R"(\w*)\((.*?)\)\1"', '""', text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\\n])*"', '""', text)
    text = re.sub(r"'(\\.|[^'\\\n])*'", "''", text)
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


def declared_name(head):
    """The function or variable a namespace-scope declaration or definition names, or None."""
    h = " ".join(head.split())
    if not h or re.match(r"^(template\s*<.*?>\s*)?(struct|class|enum|union|using|namespace|"
                         r"typedef|static_assert|extern)\b", h):
        return None
    h = re.sub(r"^template\s*<.*?>\s*", "", h)
    paren, eq = h.find("("), h.find("=")
    if paren >= 0 and (eq < 0 or paren < eq):
        m = re.search(r"(\w+)\s*$", h[:paren])
    else:
        m = re.search(r"(\w+)\s*(\[[^\]]*\])?\s*$", h if eq < 0 else h[:eq])
    return m.group(1) if m and m.group(1) not in KEYWORDS and not m.group(1)[0].isdigit() \
        else None


def scan(path):
    """(the names each anonymous namespace defines, with its enclosing named namespace), the
    named namespaces the file's code lies in, the code, and its namespace-scope using-directives
    (which a batch carries into the files after it)."""
    text = code_of(path)
    stack = []  # (kind, name) of each open brace: ("ns", "a::b"), ("anon", ns) or ("block", "")
    anon, spaces, directives = [], set(), []
    start = 0
    for m in re.finditer(r"[{};]", text):
        c = m.group()
        head = text[start:m.start()]
        named = [n for k, n in stack if k == "ns"]
        here = "::".join(named)
        if c == "{":
            ns = re.search(r"\bnamespace\s*([\w:]*)\s*$", head)
            if ns and not ns.group(1):
                stack.append(("anon", here))
            elif ns:
                stack.append(("ns", ns.group(1)))
                spaces.add("::".join(named + [ns.group(1)]))
            else:
                if stack and stack[-1][0] == "anon":
                    name = declared_name(head)
                    if name:
                        anon.append((name, stack[-1][1]))
                stack.append(("block", ""))
            start = m.end()
        elif c == "}":
            if stack:
                stack.pop()
            start = m.end()
        elif c == ";":
            if (not stack or stack[-1][0] != "block") and re.match(r"\s*using\s+namespace\b",
                                                                  head):
                directives.append(" ".join(head.split()))
            if stack and stack[-1][0] == "anon":
                name = declared_name(head)
                if name:
                    anon.append((name, stack[-1][1]))
            if not stack or stack[-1][0] != "block":
                start = m.end()
    return anon, spaces, text, directives


def cmake_list(path, opening):
    """The .cpp files named in the CMake call that starts with `opening` in `path`."""
    text = open(path, encoding="utf-8").read()
    at = text.find(opening)
    if at < 0:
        return []
    body = text[at:text.index(")", at)]
    return re.findall(r"[\w/]+\.cpp", body)


def targets():
    src = os.path.join(ROOT, "src")
    skipped = {os.path.join(src, f) for f in
               cmake_list(os.path.join(src, "CMakeLists.txt"), "set_source_files_properties(")}
    library = [os.path.join(src, f) for f in
               cmake_list(os.path.join(src, "CMakeLists.txt"), "add_library(stereobs")]
    apps = [os.path.join(ROOT, "apps", f) for f in
            cmake_list(os.path.join(ROOT, "apps", "CMakeLists.txt"), "add_executable(stereobs_cli")]
    found = {"library": library, "apps": apps}
    tree = os.path.join(src, "stereobs")
    for area in sorted(os.listdir(tree)):
        d = os.path.join(tree, area)
        if os.path.isdir(d):
            found[area + " tests"] = sorted(os.path.join(d, f) for f in os.listdir(d)
                                            if f.endswith("_test.cpp"))
    sanitized = cmake_list(os.path.join(ROOT, "tests", "CMakeLists.txt"), "set(sanitized")
    found["sanitizer tests"] = [os.path.join(tree, f) for f in sanitized]
    return {k: [f for f in v if f not in skipped] for k, v in found.items()}, len(skipped)


def check(found):
    """The problems of `found` (target: its .cpp files), in words."""
    problems = []
    for target, paths in found.items():
        scanned = {p: scan(p) for p in paths}
        for a, (_, _, _, directives) in scanned.items():
            for d in directives:
                problems.append(f"{target}: {os.path.relpath(a, ROOT)} has '{d}' at namespace "
                                f"scope, which reaches the files after it in a batch")
        for a, (anon, _, _, _) in scanned.items():
            for name, space in anon:
                use = re.compile(r"(?<![\w.:>])" + re.escape(name) + r"\b")
                for b, (_, spaces, text, _) in scanned.items():
                    inside = any(s == space or s.startswith(space + "::") or not space
                                 for s in spaces)
                    if b != a and inside and use.search(text):
                        problems.append(f"{target}: {os.path.relpath(a, ROOT)} defines "
                                        f"'{name}' in an anonymous namespace of '{space}', and "
                                        f"{os.path.relpath(b, ROOT)} names '{name}' unqualified")
    return sorted(set(problems))


def self_test():
    """The check on made-up pairs of files: it must find what it is for, and only that."""
    import tempfile
    local = ("namespace stereobs::stats {\nnamespace {\n"
             "double NormalQuantile(double confidence) { return confidence; }\n"
             "}  // namespace\n}  // namespace stereobs::stats\n")
    cases = [  # (file a, file b, problems expected)
        (local, "namespace stereobs::stats {\n"
                "double Width(double c) { return NormalQuantile(0.5 + c / 2); }\n}\n", 1),
        (local, "namespace stereobs {\nnamespace stats::inner {\n"
                "double Width(double c) { return NormalQuantile(c); }\n}\n}\n", 1),
        (local, "namespace stereobs::stats {\n"
                "double Width(double c) { return stereobs::NormalQuantile(c); }\n}\n", 0),
        (local, "namespace stereobs::io {\n"
                "double Width(double c) { return NormalQuantile(c); }\n}\n", 0),
        (local, "namespace stereobs::stats {\n// NormalQuantile(c) in a comment\n"
                "const char* kName = \"NormalQuantile(c)\";\n}\n", 0),
        ("namespace stereobs {\nnamespace {\nusing namespace portable_math;\n}\n}\n",
         "namespace stereobs {}\n", 1),
        ("namespace stereobs {\nnamespace {\nconstexpr int kLimit = 4;\n}\n}\n",
         "namespace stereobs::render {\nint Limit() { return kLimit; }\n}\n", 1),
    ]
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for n, (a, b, expected) in enumerate(cases):
            paths = [os.path.join(tmp, f"{n}_{name}.cpp") for name in ("a", "b")]
            for path, text in zip(paths, (a, b)):
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text)
            got = check({"made up": paths})
            if len(got) != expected:
                failed += 1
                print(f"case {n}: {len(got)} problems, expected {expected}: {got}")
    print(f"{len(cases)} made-up cases, {failed} wrong")
    sys.exit(1 if failed else 0)


def main():
    if "--self-test" in sys.argv[1:]:
        self_test()
    found, skipped = targets()
    files = sum(len(v) for v in found.values())
    problems = check(found)
    for p in problems:
        print(p)
    print(f"{files} files in {len(found)} targets ({skipped} compiled alone): "
          f"{len(problems)} names a batch could bind to another file's definition")
    if files < 100:
        sys.exit("too few files found: the target lists were not read")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
