#!/usr/bin/env python3
"""Make fastddsgen's generated getKey() reentrant.

fastddsgen 2.x (Debian 12) generates, per topic type, a getKey() that serialises the key into the
member buffer m_keyBuffer and hashes it with the member m_md5. Fast DDS keeps one type object per
registered type and participant and calls getKey() from the writing thread (write, unregister)
and from its receive threads (a keyed sample arriving) at the same time: on a service that both
writes and reads one type (heartbeat), two threads then write the same buffer, and a sample can be
filed under another instance's handle. ThreadSanitizer reported it on every stage service.

This script rewrites each getKey() body of <name>PubSubTypes.cxx to use a per-thread buffer and a
local MD5, in place, and fails (exit 1, naming what it did not find) if the generated code does
not have the shape it expects, so that a new fastddsgen cannot silently skip the fix.

usage: patch_fastddsgen.py <generated PubSubTypes.cxx>
"""
import re
import sys

MARKER = "// bftsmpc: reentrant getKey (idl/patch_fastddsgen.py)"

# One generated getKey(): from its signature to the closing brace at the function's indentation.
GETKEY = re.compile(
    r"(?P<indent>[ ]*)bool (?P<type>\w+)PubSubType::getKey\(.*?\n(?P=indent)\}\n", re.DOTALL)
BUFFER_USE = "reinterpret_cast<char*>(m_keyBuffer)"
RAW_BUFFER_COMMENT = "// Object that manages the raw buffer."


def patch_one(match: re.Match) -> str:
    body = match.group(0)
    type_name = match.group("type")
    if BUFFER_USE not in body or RAW_BUFFER_COMMENT not in body:
        raise ValueError(f"{type_name}PubSubType::getKey: generated code has an unknown shape")
    inner = match.group("indent") + "    "
    declaration = (
        f"{MARKER}\n"
        f"{inner}thread_local std::vector<unsigned char> key_buffer;\n"
        f"{inner}key_buffer.assign(std::max<size_t>({type_name}::getKeyMaxCdrSerializedSize(), 16), 0);\n"
        f"{inner}MD5 md5;\n"
        f"{inner}{RAW_BUFFER_COMMENT}")
    body = body.replace(RAW_BUFFER_COMMENT, declaration, 1)
    body = body.replace(BUFFER_USE, "reinterpret_cast<char*>(key_buffer.data())")
    body = body.replace("m_md5.", "md5.")
    body = body.replace("m_keyBuffer[", "key_buffer[")
    body = body.replace("m_keyBuffer", "key_buffer.data()")
    left = [name for name in ("m_keyBuffer", "m_md5") if name in body]
    if left:
        raise ValueError(f"{type_name}PubSubType::getKey still uses {', '.join(left)}")
    return body


def patch(text: str) -> str:
    if MARKER in text:
        return text
    if not GETKEY.search(text):
        raise ValueError("no <Type>PubSubType::getKey found")
    text = GETKEY.sub(patch_one, text)
    include = '#include "'
    at = text.find(include)
    if at < 0:
        raise ValueError("no #include to put <algorithm> and <vector> before")
    return text[:at] + "#include <algorithm>\n#include <vector>\n" + text[at:]


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    path = sys.argv[1]
    with open(path, encoding="utf-8") as f:
        text = f.read()
    try:
        patched = patch(text)
    except ValueError as error:
        print(f"patch_fastddsgen.py: {path}: {error}", file=sys.stderr)
        return 1
    if patched != text:
        with open(path, "w", encoding="utf-8") as f:
            f.write(patched)
    return 0


if __name__ == "__main__":
    sys.exit(main())
