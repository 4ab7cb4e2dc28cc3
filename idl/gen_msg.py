#!/usr/bin/python3
"""Generate the vendor-free message structs and the per-backend converters from the IDL.

Usage: gen_msg.py IDL OUT_DIR

Writes (only when the content changes, so rebuilds stay incremental):
  OUT_DIR/include/bftsmpc/msg/messages.hpp  plain C++ structs (namespace bftsmpc::msg), TypeId,
                                            TypeTraits<T>, visit_fields()
  OUT_DIR/fastdds/bftsmpc_wire_fastdds_ops.{hpp,cpp}  msg <-> fastddsgen classes, TopicDataType factory
  OUT_DIR/cyclone/bftsmpc_wire_cyclone_ops.{hpp,cpp}  msg <-> idlc C structs, descriptors, dds_write

Only the IDL subset the project needs is accepted (see the header of idl/bftsmpc_wire.idl);
anything else is an error with file and line, so a new construct cannot be silently mis-mapped.
Standard library only.
"""

import os
import re
import sys

PRIMITIVES = {
    "boolean": "bool",
    "octet": "uint8_t",
    "short": "int16_t",
    "unsigned short": "uint16_t",
    "long": "int32_t",
    "unsigned long": "uint32_t",
    "long long": "int64_t",
    "unsigned long long": "uint64_t",
    "float": "float",
    "double": "double",
}
TOPIC_HEADER = [("long long", "source_timestamp_ns"), ("long long", "step")]


class IdlError(Exception):
    pass


class Type:
    """kind: prim | string | seq | struct ; elem for seq; name for prim/struct."""

    def __init__(self, kind, name=None, elem=None):
        self.kind, self.name, self.elem = kind, name, elem

    def cpp(self):
        if self.kind == "prim":
            return PRIMITIVES[self.name]
        if self.kind == "string":
            return "std::string"
        if self.kind == "seq":
            return "std::vector<%s>" % self.elem.cpp()
        return self.name

    def idl(self):
        if self.kind == "prim":
            return self.name
        if self.kind == "string":
            return "string"
        if self.kind == "seq":
            return "sequence<%s>" % self.elem.idl()
        return self.name


class Member:
    def __init__(self, typ, name, array, key, doc, line):
        self.type, self.name, self.array, self.key, self.doc, self.line = typ, name, array, key, doc, line


class Struct:
    def __init__(self, name, doc, line):
        self.name, self.doc, self.line = name, doc, line
        self.members = []
        self.is_topic = False


def tokenize(text, path):
    """Yields (token, line, preceding_comment_lines). Comments directly above a token are kept."""
    toks = []
    pending_doc = []
    line = 1
    i = 0
    n = len(text)
    last_line_with_token = 0
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
            continue
        if c.isspace():
            i += 1
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            body = text[i + 2:j].strip()
            if last_line_with_token == line and toks:
                # trailing comment: belongs to the previous member
                toks[-1][3].append(body)
            else:
                if pending_doc and pending_doc[-1][0] != line - 1:
                    pending_doc = []
                pending_doc.append((line, body))
            i = j
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i)
            if j < 0:
                raise IdlError("%s:%d: unterminated comment" % (path, line))
            line += text.count("\n", i, j)
            i = j + 2
            pending_doc = []
            continue
        if c == "#":
            raise IdlError("%s:%d: preprocessor directives are not supported by gen_msg.py" % (path, line))
        m = re.match(r"@?[A-Za-z_][A-Za-z0-9_]*|\d+|::|[{}<>;\[\],():]", text[i:])
        if not m:
            raise IdlError("%s:%d: unexpected character %r" % (path, line, c))
        doc = [b for (l, b) in pending_doc] if pending_doc and pending_doc[-1][0] == line - 1 else []
        pending_doc = []
        toks.append([m.group(0), line, doc, []])
        last_line_with_token = line
        i += len(m.group(0))
    return toks


class Parser:
    def __init__(self, toks, path):
        self.toks, self.i, self.path = toks, 0, path
        self.modules = []
        self.structs = []
        self.by_name = {}

    def peek(self, k=0):
        return self.toks[self.i + k][0] if self.i + k < len(self.toks) else None

    def line(self):
        return self.toks[min(self.i, len(self.toks) - 1)][1]

    def err(self, msg):
        raise IdlError("%s:%d: %s" % (self.path, self.line(), msg))

    def take(self, expected=None):
        if self.i >= len(self.toks):
            self.err("unexpected end of file" + (", expected %r" % expected if expected else ""))
        t = self.toks[self.i]
        if expected is not None and t[0] != expected:
            self.err("expected %r, found %r" % (expected, t[0]))
        self.i += 1
        return t

    def parse(self):
        self.parse_scope(top=True)
        if not self.structs:
            self.err("no struct found")
        return self

    def parse_scope(self, top=False):
        while self.i < len(self.toks):
            t = self.peek()
            if t == "}":
                if top:
                    self.err("unbalanced '}'")
                return
            if t == "module":
                self.take()
                name = self.take()[0]
                if self.structs:
                    self.err("module %s after a struct: use one nested module path for all types" % name)
                self.modules.append(name)
                self.take("{")
                self.parse_scope()
                self.take("}")
                self.take(";")
            elif t in ("@final", "struct"):
                self.parse_struct()
            elif t and t.startswith("@"):
                self.err("annotation %s is not supported here (types must be @final)" % t)
            else:
                self.err("unsupported construct %r (only module and @final struct)" % t)

    def parse_type(self):
        t = self.take()[0]
        if t == "unsigned":
            nxt = self.take()[0]
            if nxt == "long" and self.peek() == "long":
                self.take()
                return Type("prim", "unsigned long long")
            if nxt in ("long", "short"):
                return Type("prim", "unsigned " + nxt)
            self.err("unsupported type 'unsigned %s'" % nxt)
        if t == "long" and self.peek() == "long":
            self.take()
            return Type("prim", "long long")
        if t in PRIMITIVES:
            return Type("prim", t)
        if t == "string":
            if self.peek() == "<":
                self.err("bounded strings are not supported")
            return Type("string")
        if t == "sequence":
            self.take("<")
            elem = self.parse_type()
            if self.peek() == ",":
                self.err("bounded sequences are not supported")
            self.take(">")
            if elem.kind == "seq":
                self.err("sequence of sequence is not supported: wrap the inner one in a struct")
            if elem.kind == "prim" and elem.name == "boolean":
                self.err("sequence<boolean> is not supported (std::vector<bool> has no data())")
            return Type("seq", elem=elem)
        if t in self.by_name:
            return Type("struct", t)
        if t in ("enum", "union", "typedef", "any", "char", "wchar", "wstring", "int8", "uint8", "map"):
            self.err("type %r is not supported by gen_msg.py" % t)
        self.err("unknown type %r (structs must be defined before use)" % t)

    def parse_struct(self):
        first = self.toks[self.i]
        doc = first[2]
        final = False
        while self.peek() and self.peek().startswith("@"):
            a = self.take()[0]
            if a != "@final":
                self.err("annotation %s not supported on a struct (use @final)" % a)
            final = True
        self.take("struct")
        name_tok = self.take()
        name = name_tok[0]
        if not final:
            raise IdlError("%s:%d: struct %s must be @final (Fast DDS <-> Cyclone interop)" % (self.path, name_tok[1], name))
        if name in self.by_name:
            self.err("struct %s defined twice" % name)
        s = Struct(name, doc, name_tok[1])
        self.take("{")
        while self.peek() != "}":
            mdoc = self.toks[self.i][2]
            mline = self.line()
            key = False
            while self.peek() and self.peek().startswith("@"):
                a = self.take()[0]
                if a != "@key":
                    self.err("annotation %s not supported on a member (only @key)" % a)
                key = True
            typ = self.parse_type()
            mname_tok = self.take()
            mname = mname_tok[0]
            if not re.match(r"^[a-z][a-z0-9_]*$", mname):
                self.err("member %s.%s: use snake_case names" % (name, mname))
            array = None
            if self.peek() == "[":
                self.take()
                num = self.take()[0]
                if not num.isdigit() or int(num) < 1:
                    self.err("array size must be a positive integer literal")
                array = int(num)
                self.take("]")
                if self.peek() == "[":
                    self.err("multi-dimensional arrays are not supported")
                if typ.kind != "prim" or typ.name == "boolean":
                    self.err("arrays of %s are not supported (only numeric primitives)" % typ.idl())
            semi = self.take(";")
            if key and (typ.kind not in ("prim", "string") or array):
                self.err("@key member %s.%s must be a primitive or a string" % (name, mname))
            mdoc = mdoc + semi[3] + mname_tok[3]
            if any(m.name == mname for m in s.members):
                self.err("member %s.%s defined twice" % (name, mname))
            s.members.append(Member(typ, mname, array, key, mdoc, mline))
        self.take("}")
        self.take(";")
        if not s.members:
            raise IdlError("%s:%d: struct %s is empty" % (self.path, s.line, name))
        self.structs.append(s)
        self.by_name[name] = s


def classify(p):
    nested = set()
    for s in p.structs:
        for m in s.members:
            t = m.type.elem if m.type.kind == "seq" else m.type
            if t.kind == "struct":
                nested.add(t.name)
    for s in p.structs:
        s.is_topic = s.name not in nested
        if s.is_topic:
            head = [(m.type.idl(), m.name) for m in s.members[:2]]
            if head != TOPIC_HEADER:
                raise IdlError("%s:%d: topic type %s must start with 'long long source_timestamp_ns; long long step;'"
                               % (p.path, s.line, s.name))
        else:
            if any(m.key for m in s.members):
                raise IdlError("%s:%d: nested struct %s cannot have @key members" % (p.path, s.line, s.name))


def doc_lines(doc, indent):
    return "".join("%s/// %s\n" % (indent, d) if d else "%s///\n" % indent for d in doc)


def cpp_member_type(m):
    if m.array:
        return "std::array<%s, %d>" % (m.type.cpp(), m.array)
    return m.type.cpp()


def cpp_default(m):
    if m.array:
        return "{}"
    if m.type.kind == "prim":
        return " = false" if m.type.name == "boolean" else " = 0"
    return ""


def gen_messages(p, idl_name):
    ns_wire = "::".join(p.modules)
    topics = [s for s in p.structs if s.is_topic]
    o = []
    o.append("#pragma once\n// GENERATED by idl/gen_msg.py from idl/%s. DO NOT EDIT: change the IDL.\n" % idl_name)
    o.append("//\n// Vendor-free message structs: the same fields, in the same order, as the IDL types of module\n"
             "// %s. Services use only these; the transport converts them to the backends' types.\n"
             "// Plain value types: copyable, comparable with ==, no invariants enforced here.\n\n" % ns_wire)
    o.append("#include <array>\n#include <cstddef>\n#include <cstdint>\n#include <string>\n#include <string_view>\n#include <vector>\n\n")
    o.append("namespace bftsmpc::msg {\n\n")
    for s in p.structs:
        o.append(doc_lines(s.doc, ""))
        if s.is_topic:
            keys = [m.name for m in s.members if m.key]
            o.append("/// Topic type \"%s::%s\"; key: %s.\n" % (ns_wire, s.name, ", ".join(keys) if keys else "none"))
        o.append("struct %s {\n" % s.name)
        for m in s.members:
            if m.key:
                o.append("  /// @key\n")
            o.append(doc_lines(m.doc, "  "))
            o.append("  %s %s%s;\n" % (cpp_member_type(m), m.name, cpp_default(m)))
        o.append("\n  bool operator==(const %s&) const = default;\n};\n\n" % s.name)
    o.append("/// Every topic type, in IDL order.\nenum class TypeId : int {\n")
    for s in topics:
        o.append("  %s,\n" % s.name)
    o.append("};\ninline constexpr std::size_t kNumTypes = %d;\n\n" % len(topics))
    o.append("/// Compile-time facts about a topic type T.\ntemplate <typename T>\nstruct TypeTraits;\n\n")
    for s in topics:
        keys = [m.name for m in s.members if m.key]
        o.append("template <>\nstruct TypeTraits<%s> {\n" % s.name)
        o.append("  static constexpr TypeId id = TypeId::%s;\n" % s.name)
        o.append("  /// The DDS type name, identical for both backends.\n")
        o.append("  static constexpr std::string_view type_name = \"%s::%s\";\n" % (ns_wire, s.name))
        o.append("  static constexpr bool keyed = %s;\n" % ("true" if keys else "false"))
        o.append("  static constexpr std::array<std::string_view, %d> key_fields{%s};\n" %
                 (len(keys), ", ".join('"%s"' % k for k in keys)))
        o.append("};\n\n")
    o.append("/// The DDS type name of a type id.\ninline constexpr std::string_view type_name(TypeId id) {\n  switch (id) {\n")
    for s in topics:
        o.append("    case TypeId::%s: return TypeTraits<%s>::type_name;\n" % (s.name, s.name))
    o.append("  }\n  return {};\n}\n\n")
    o.append("/// Calls v(name, field) for every member of s, in IDL order (const and non-const). Nested\n"
             "/// structs are passed as one field; call visit_fields on them to recurse.\n")
    for s in p.structs:
        for const in ("const ", ""):
            o.append("template <typename V>\nvoid visit_fields(%s%s& s, V&& v) {\n" % (const, s.name))
            for m in s.members:
                o.append("  v(\"%s\", s.%s);\n" % (m.name, m.name))
            o.append("}\n")
    o.append("\n}  // namespace bftsmpc::msg\n")
    return "".join(o)


def gen_fastdds(p, idl_base):
    ns_wire = "::" + "::".join(p.modules)
    topics = [s for s in p.structs if s.is_topic]
    hpp = []
    hpp.append("#pragma once\n// GENERATED by idl/gen_msg.py. DO NOT EDIT.\n// Fast DDS side: conversions between bftsmpc::msg structs and the fastddsgen classes.\n\n")
    hpp.append("#include \"bftsmpc/msg/messages.hpp\"\n\n")
    hpp.append("#include <fastdds/dds/publisher/DataWriter.hpp>\n#include <fastdds/dds/subscriber/DataReader.hpp>\n"
               "#include <fastdds/dds/subscriber/SampleInfo.hpp>\n#include <fastdds/dds/topic/TopicDataType.hpp>\n\n")
    hpp.append("namespace bftsmpc::wire_fastdds {\n\n")
    hpp.append("using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;\n"
               "/// Returns the msg struct to fill for the next valid sample.\n"
               "using SinkFn = void* (*)(void* ctx, const eprosima::fastdds::dds::SampleInfo& info);\n\n")
    hpp.append("/// Per-type operations, indexed by msg::TypeId.\n"
               "/// make_type(): a new TopicDataType (a TypeSupport takes ownership).\n"
               "/// write(): converts the msg struct and writes it.\n"
               "/// unregister(): converts the msg struct and unregisters the instance of its key.\n"
               "/// fetch(): read or take (any sample/view/instance state, with loans) up to max samples\n"
               "///   (LENGTH_UNLIMITED = all), converting each valid one into sink(ctx, info); *count = valid ones.\n")
    hpp.append("struct TypeOps {\n  const char* type_name;\n  eprosima::fastdds::dds::TopicDataType* (*make_type)();\n"
               "  ReturnCode (*write)(eprosima::fastdds::dds::DataWriter* writer, const void* msg);\n"
               "  ReturnCode (*unregister)(eprosima::fastdds::dds::DataWriter* writer, const void* msg);\n"
               "  ReturnCode (*fetch)(eprosima::fastdds::dds::DataReader* reader, bool take, int32_t max, SinkFn sink,\n"
               "                      void* ctx, std::size_t* count);\n};\n\n")
    hpp.append("const TypeOps& type_ops(msg::TypeId id);\n\n}  // namespace bftsmpc::wire_fastdds\n")

    c = []
    c.append("// GENERATED by idl/gen_msg.py. DO NOT EDIT.\n#include \"bftsmpc_wire_fastdds_ops.hpp\"\n\n")
    c.append("#include \"%s.h\"\n#include \"%sPubSubTypes.h\"\n\n#include <fastdds/dds/core/LoanableSequence.hpp>\n\n#include <cstdlib>\n\n" % (idl_base, idl_base))
    c.append("namespace bftsmpc::wire_fastdds {\nnamespace {\n\n")
    for s in p.structs:
        c.append("void to_v(const msg::%s& p, %s::%s& v);\nvoid from_v(const %s::%s& v, msg::%s& p);\n" %
                 (s.name, ns_wire, s.name, ns_wire, s.name, s.name))
    c.append("\n")
    for s in p.structs:
        c.append("void to_v(const msg::%s& p, %s::%s& v) {\n" % (s.name, ns_wire, s.name))
        for m in s.members:
            if m.type.kind == "struct":
                c.append("  to_v(p.%s, v.%s());\n" % (m.name, m.name))
            elif m.type.kind == "seq" and m.type.elem.kind == "struct":
                c.append("  v.%s().resize(p.%s.size());\n" % (m.name, m.name))
                c.append("  for (std::size_t i = 0; i < p.%s.size(); ++i) to_v(p.%s[i], v.%s()[i]);\n" % (m.name, m.name, m.name))
            else:
                c.append("  v.%s() = p.%s;\n" % (m.name, m.name))
        c.append("}\n\nvoid from_v(const %s::%s& v, msg::%s& p) {\n" % (ns_wire, s.name, s.name))
        for m in s.members:
            if m.type.kind == "struct":
                c.append("  from_v(v.%s(), p.%s);\n" % (m.name, m.name))
            elif m.type.kind == "seq" and m.type.elem.kind == "struct":
                c.append("  p.%s.resize(v.%s().size());\n" % (m.name, m.name))
                c.append("  for (std::size_t i = 0; i < p.%s.size(); ++i) from_v(v.%s()[i], p.%s[i]);\n" % (m.name, m.name, m.name))
            else:
                c.append("  p.%s = v.%s();\n" % (m.name, m.name))
        c.append("}\n\n")
    c.append("template <typename V, typename M>\n"
             "ReturnCode fetch_t(eprosima::fastdds::dds::DataReader* r, bool take, int32_t max, SinkFn sink, void* ctx,\n"
             "                   std::size_t* count) {\n"
             "  eprosima::fastdds::dds::LoanableSequence<V> data;\n  eprosima::fastdds::dds::SampleInfoSeq infos;\n"
             "  *count = 0;\n  ReturnCode rc = take ? r->take(data, infos, max) : r->read(data, infos, max);\n"
             "  if (rc == ReturnCode::RETCODE_NO_DATA) return ReturnCode::RETCODE_OK;\n  if (rc != ReturnCode::RETCODE_OK) return rc;\n"
             "  for (eprosima::fastdds::dds::LoanableCollection::size_type i = 0; i < infos.length(); ++i) {\n"
             "    if (!infos[i].valid_data) continue;\n    from_v(data[i], *static_cast<M*>(sink(ctx, infos[i])));\n    ++*count;\n  }\n"
             "  return r->return_loan(data, infos);\n}\n\n")
    c.append("template <typename V, typename M>\nReturnCode write_t(eprosima::fastdds::dds::DataWriter* w, const void* m) {\n"
             "  V v;\n  to_v(*static_cast<const M*>(m), v);\n  return w->write(&v, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);\n}\n\n")
    c.append("template <typename V, typename M>\nReturnCode unregister_t(eprosima::fastdds::dds::DataWriter* w, const void* m) {\n"
             "  V v;\n  to_v(*static_cast<const M*>(m), v);\n"
             "  return w->unregister_instance(&v, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);\n}\n\n")
    c.append("}  // namespace\n\nconst TypeOps& type_ops(msg::TypeId id) {\n  static const TypeOps ops[] = {\n")
    for s in topics:
        c.append("      {\"%s\", []() -> eprosima::fastdds::dds::TopicDataType* { return new %s::%sPubSubType(); },\n"
                 % (ns_wire[2:] + "::" + s.name, ns_wire, s.name))
        c.append("       &write_t<%s::%s, msg::%s>, &unregister_t<%s::%s, msg::%s>, &fetch_t<%s::%s, msg::%s>},\n"
                 % (ns_wire, s.name, s.name, ns_wire, s.name, s.name, ns_wire, s.name, s.name))
    c.append("  };\n  const auto i = static_cast<std::size_t>(id);\n  if (i >= msg::kNumTypes) std::abort();  // unreachable: TypeId is closed\n  return ops[i];\n}\n\n}  // namespace bftsmpc::wire_fastdds\n")
    return "".join(hpp), "".join(c)


def gen_cyclone(p, idl_base):
    cpre = "_".join(p.modules)
    topics = [s for s in p.structs if s.is_topic]
    hpp = []
    hpp.append("#pragma once\n// GENERATED by idl/gen_msg.py. DO NOT EDIT.\n// Cyclone DDS side: conversions between bftsmpc::msg structs and the idlc C structs.\n\n")
    hpp.append("#include \"bftsmpc/msg/messages.hpp\"\n#include \"dds/dds.h\"\n\n")
    hpp.append("namespace bftsmpc::wire_cyclone {\n\n")
    hpp.append("/// Per-type operations, indexed by msg::TypeId. write() converts a msg struct to the C struct\n"
               "/// (borrowing its strings and buffers) and calls dds_write; unregister() the same with\n"
               "/// dds_unregister_instance; from_c() copies a C sample into a\n"
               "/// msg struct (null strings become \"\").\n")
    hpp.append("struct TypeOps {\n  const char* type_name;\n  const dds_topic_descriptor_t* descriptor;\n"
               "  dds_return_t (*write)(dds_entity_t writer, const void* msg);\n"
               "  dds_return_t (*unregister)(dds_entity_t writer, const void* msg);\n  void (*from_c)(const void* c_sample, void* msg);\n};\n\n")
    hpp.append("const TypeOps& type_ops(msg::TypeId id);\n\n}  // namespace bftsmpc::wire_cyclone\n")

    c = []
    c.append("// GENERATED by idl/gen_msg.py. DO NOT EDIT.\n#include \"bftsmpc_wire_cyclone_ops.hpp\"\n\n")
    c.append("#include \"%s.h\"\n\n#include <algorithm>\n#include <cstdlib>\n#include <memory>\n#include <vector>\n\n" % idl_base)
    c.append("namespace bftsmpc::wire_cyclone {\nnamespace {\n\n")
    c.append("// Owns the temporary C arrays a write needs (sequences of structs and of strings).\n"
             "class Arena {\n public:\n  template <typename E>\n  E* alloc(std::size_t n) {\n"
             "    if (n == 0) return nullptr;\n    auto* p = new E[n]();\n"
             "    blocks_.push_back(std::shared_ptr<void>(p, [](void* q) { delete[] static_cast<E*>(q); }));\n"
             "    return p;\n  }\n\n private:\n  std::vector<std::shared_ptr<void>> blocks_;\n};\n\n")
    c.append("inline std::string str_of(const char* s) { return s ? std::string(s) : std::string(); }\n\n")
    for s in p.structs:
        c.append("void to_c(const msg::%s& p, %s_%s& c, Arena& a);\nvoid from_c(const %s_%s& c, msg::%s& p);\n" %
                 (s.name, cpre, s.name, cpre, s.name, s.name))
    c.append("\n")
    for s in p.structs:
        cs = "%s_%s" % (cpre, s.name)
        c.append("void to_c(const msg::%s& p, %s& c, [[maybe_unused]] Arena& a) {\n" % (s.name, cs))
        for m in s.members:
            t = m.type
            if m.array:
                c.append("  std::copy(p.%s.begin(), p.%s.end(), c.%s);\n" % (m.name, m.name, m.name))
            elif t.kind == "prim":
                c.append("  c.%s = p.%s;\n" % (m.name, m.name))
            elif t.kind == "string":
                c.append("  c.%s = const_cast<char*>(p.%s.c_str());\n" % (m.name, m.name))
            elif t.kind == "struct":
                c.append("  to_c(p.%s, c.%s, a);\n" % (m.name, m.name))
            else:
                e = t.elem
                c.append("  c.%s._length = c.%s._maximum = static_cast<uint32_t>(p.%s.size());\n" % (m.name, m.name, m.name))
                c.append("  c.%s._release = false;\n" % m.name)
                if e.kind == "prim":
                    c.append("  c.%s._buffer = const_cast<%s*>(p.%s.data());\n" % (m.name, e.cpp(), m.name))
                elif e.kind == "string":
                    c.append("  c.%s._buffer = a.alloc<char*>(p.%s.size());\n" % (m.name, m.name))
                    c.append("  for (std::size_t i = 0; i < p.%s.size(); ++i) c.%s._buffer[i] = const_cast<char*>(p.%s[i].c_str());\n"
                             % (m.name, m.name, m.name))
                else:
                    c.append("  c.%s._buffer = a.alloc<%s_%s>(p.%s.size());\n" % (m.name, cpre, e.name, m.name))
                    c.append("  for (std::size_t i = 0; i < p.%s.size(); ++i) to_c(p.%s[i], c.%s._buffer[i], a);\n"
                             % (m.name, m.name, m.name))
        c.append("}\n\nvoid from_c(const %s& c, msg::%s& p) {\n" % (cs, s.name))
        for m in s.members:
            t = m.type
            if m.array:
                c.append("  std::copy(c.%s, c.%s + %d, p.%s.begin());\n" % (m.name, m.name, m.array, m.name))
            elif t.kind == "prim":
                c.append("  p.%s = c.%s;\n" % (m.name, m.name))
            elif t.kind == "string":
                c.append("  p.%s = str_of(c.%s);\n" % (m.name, m.name))
            elif t.kind == "struct":
                c.append("  from_c(c.%s, p.%s);\n" % (m.name, m.name))
            else:
                e = t.elem
                c.append("  p.%s.resize(c.%s._length);\n" % (m.name, m.name))
                if e.kind == "prim":
                    c.append("  if (c.%s._length > 0) std::copy(c.%s._buffer, c.%s._buffer + c.%s._length, p.%s.begin());\n"
                             % (m.name, m.name, m.name, m.name, m.name))
                elif e.kind == "string":
                    c.append("  for (uint32_t i = 0; i < c.%s._length; ++i) p.%s[i] = str_of(c.%s._buffer[i]);\n"
                             % (m.name, m.name, m.name))
                else:
                    c.append("  for (uint32_t i = 0; i < c.%s._length; ++i) from_c(c.%s._buffer[i], p.%s[i]);\n"
                             % (m.name, m.name, m.name))
        c.append("}\n\n")
    c.append("}  // namespace\n\nconst TypeOps& type_ops(msg::TypeId id) {\n  static const TypeOps ops[] = {\n")
    for s in topics:
        cs = "%s_%s" % (cpre, s.name)
        c.append("      {\"%s\", &%s_desc,\n" % ("::".join(p.modules) + "::" + s.name, cs))
        c.append("       [](dds_entity_t w, const void* m) -> dds_return_t {\n"
                 "         Arena a;\n         %s c{};\n         to_c(*static_cast<const msg::%s*>(m), c, a);\n"
                 "         return dds_write(w, &c);\n       },\n" % (cs, s.name))
        c.append("       [](dds_entity_t w, const void* m) -> dds_return_t {\n"
                 "         Arena a;\n         %s c{};\n         to_c(*static_cast<const msg::%s*>(m), c, a);\n"
                 "         return dds_unregister_instance(w, &c);\n       },\n" % (cs, s.name))
        c.append("       [](const void* cs, void* m) { from_c(*static_cast<const %s*>(cs), *static_cast<msg::%s*>(m)); }},\n"
                 % (cs, s.name))
    c.append("  };\n  const auto i = static_cast<std::size_t>(id);\n  if (i >= msg::kNumTypes) std::abort();  // unreachable: TypeId is closed\n  return ops[i];\n}\n\n}  // namespace bftsmpc::wire_cyclone\n")
    return "".join(hpp), "".join(c)


def write_if_changed(path, content):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if os.path.exists(path):
        with open(path) as f:
            if f.read() == content:
                return
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(content)
    os.replace(tmp, path)


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: gen_msg.py IDL OUT_DIR\n")
        return 2
    idl, out = argv[1], argv[2]
    with open(idl) as f:
        text = f.read()
    try:
        p = Parser(tokenize(text, idl), idl).parse()
        classify(p)
    except IdlError as e:
        sys.stderr.write("gen_msg.py: error: %s\n" % e)
        return 1
    base = os.path.splitext(os.path.basename(idl))[0]
    write_if_changed(os.path.join(out, "include/bftsmpc/msg/messages.hpp"), gen_messages(p, os.path.basename(idl)))
    h, c = gen_fastdds(p, base)
    write_if_changed(os.path.join(out, "fastdds/bftsmpc_wire_fastdds_ops.hpp"), h)
    write_if_changed(os.path.join(out, "fastdds/bftsmpc_wire_fastdds_ops.cpp"), c)
    h, c = gen_cyclone(p, base)
    write_if_changed(os.path.join(out, "cyclone/bftsmpc_wire_cyclone_ops.hpp"), h)
    write_if_changed(os.path.join(out, "cyclone/bftsmpc_wire_cyclone_ops.cpp"), c)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
