#!/usr/bin/env python3
"""The rest of the C++ API reference, from Doxygen's XML: every class, struct, free function,
enum, typedef and variable that a public header (include/gpcomp, not detail/) declares and that
docs/reference/cpp-api.md does not already render, as Breathe directives on one page, header by
header. tools/build-docs.sh writes it to _generated/cpp-headers.md; cpp-api.md links to it. It
also edits the XML in place: see drop_imported_members.

Usage: tools/docs/cpp_reference.py --xml DOXYGEN_XML --page docs/reference/cpp-api.md --out FILE.md
"""
import argparse
import os
import re
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DIRECTIVE = re.compile(r"^\.\. doxygen(class|struct|function|enum|typedef|variable|union)::\s*([^(\s]+)", re.M)
KINDS = {"func": "function", "enum": "enum", "typedef": "typedef", "var": "variable"}


def declared_on(page):
    """The qualified names the hand-written page already renders."""
    with open(page) as f:
        return {m.group(2) for m in DIRECTIVE.finditer(f.read())}


def top_level_arguments(argsstring):
    """A function's parameter list without default values or trailing qualifiers."""
    inner = argsstring[argsstring.index("(") + 1: argsstring.rindex(")")]
    parts, depth, current = [], 0, ""
    for c in inner:
        if c in "<([{":
            depth += 1
        elif c in ">)]}":
            depth -= 1
        if c == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += c
    if current.strip():
        parts.append(current)
    return ", ".join(re.split(r"\s*=(?!=)", p, maxsplit=1)[0].strip() for p in parts)


def header_of(element):
    """The header a compound or member is declared in, as gpcomp/..., or None."""
    location = element.find("location")
    path = location.get("file", "") if location is not None else ""
    at = path.rfind("include/gpcomp/")
    return path[at + len("include/"):] if at >= 0 else None


def declarations(xml_dir):
    """{header: [(directive, qualified name, signature or None)]} of every public declaration."""
    index = ET.parse(os.path.join(xml_dir, "index.xml")).getroot()
    compounds = [(c.get("kind"), c.get("refid")) for c in index.findall("compound")]
    classes = {}
    for kind, refid in compounds:
        if kind in ("class", "struct"):
            definition = ET.parse(os.path.join(xml_dir, refid + ".xml")).find("compounddef")
            classes[definition.findtext("compoundname")] = (kind, header_of(definition))
    found = {}
    for name, (kind, header) in classes.items():
        if header and name.rsplit("::", 1)[0] not in classes:  # nested ones come with their parent
            found.setdefault(header, []).append((kind, name, None))
    for kind, refid in compounds:
        if kind != "namespace":
            continue
        definition = ET.parse(os.path.join(xml_dir, refid + ".xml")).find("compounddef")
        namespace = definition.findtext("compoundname")
        for section in definition.findall("sectiondef"):
            directive = KINDS.get(section.get("kind"))
            for member in section.findall("memberdef") if directive else []:
                header = header_of(member)
                if not header:
                    continue
                signature = top_level_arguments(member.findtext("argsstring") or "()") if directive == "function" else None
                found.setdefault(header, []).append((directive, f"{namespace}::{member.findtext('name')}", signature))
    return found


def drop_imported_members(xml_dir):
    """Removes from each class's XML the members a using-declaration brings in from a base class
    (Doxygen lists them again under the derived class, with the base's declaration, which Sphinx
    then reads as a duplicate); the base class shows them."""
    index = ET.parse(os.path.join(xml_dir, "index.xml")).getroot()
    dropped = 0
    for compound in index.findall("compound"):
        if compound.get("kind") not in ("class", "struct"):
            continue
        path = os.path.join(xml_dir, compound.get("refid") + ".xml")
        tree = ET.parse(path)
        definition = tree.find("compounddef")
        scope = definition.findtext("compoundname") + "::"
        changed = False
        for section in definition.findall("sectiondef"):
            for member in section.findall("memberdef"):
                declared = (member.findtext("definition") or "").split("(")[0]
                if "::" in declared and scope not in declared and member.get("kind") == "function":
                    section.remove(member)
                    changed = True
                    dropped += 1
        if changed:
            tree.write(path, encoding="UTF-8", xml_declaration=True)
    return dropped


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--xml", required=True)
    parser.add_argument("--page", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    skip = declared_on(args.page)
    dropped = drop_imported_members(args.xml)
    found = declarations(args.xml)
    headers = sorted(h for h in found if "/detail/" not in h)
    lines = ["# C++ API: every public header", "",
             "Each public header of `include/gpcomp/`, with what it declares beyond the", "[C++ API](../reference/cpp-api.md)",
             "page, read by Doxygen from the header. The header comments say what each computes.", ""]
    rendered = 0
    for relative in headers:
        todo = [e for e in found[relative] if e[1] not in skip and "::detail::" not in e[1]]
        seen = set()
        todo = [e for e in todo if not ((e[0], e[1], e[2]) in seen or seen.add((e[0], e[1], e[2])))]
        if not todo:
            continue
        lines += [f"## `{relative}`", "", "```{eval-rst}"]
        for kind, name, signature in todo:
            if kind in ("class", "struct"):
                lines += [f".. doxygen{kind}:: {name}", "   :members:", "   :undoc-members:", ""]
            elif kind == "function":
                lines += [f".. doxygenfunction:: {name}({signature})", ""]
            else:
                lines += [f".. doxygen{kind}:: {name}", ""]
            rendered += 1
        lines += ["```", ""]
    with open(args.out, "w") as f:
        f.write("\n".join(lines))
    print(f"cpp_reference: {rendered} declarations of {len(headers)} headers -> {args.out} "
          f"({dropped} members imported by using-declarations left to their base classes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
