// WithSequenceDheaders (common/dds/recording_idl.h): a hand-worked IDL, and
// the stack's own schema (idl/iac.idl): exactly WorldSpec's three sequences
// of structs and Primitive's none get a DHEADER member.
#include "common/dds/recording_idl.h"

#include <gtest/gtest.h>

#include <string>

#include "common/dds/raw.h"

namespace {

using iac::dds::StackIdl;
using iac::dds::StackRecordingIdl;
using iac::dds::WithSequenceDheaders;

TEST(RecordingIdl, HandWorked) {
  const std::string in =
      "module m {\n"
      "  @nested @appendable struct P { string n; };\n"
      "  @appendable struct S {\n"
      "    sequence<float> f;      // primitive: kept\n"
      "    sequence<P> ps;         // struct\n"
      "\tsequence< string , 4 > names;\n"
      "    sequence<m::P> qs;\n"
      "    sequence<uint64> u;\n"
      "  };\n"
      "};\n";
  const std::string want =
      "module m {\n"
      "  @nested @appendable struct P { string n; };\n"
      "  @appendable struct S {\n"
      "    sequence<float> f;      // primitive: kept\n"
      "    uint32 ps_dheader;  // XCDR2 DHEADER of `ps` (docs/mcap.md)\n"
      "    sequence<P> ps;         // struct\n"
      "\tuint32 names_dheader;  // XCDR2 DHEADER of `names` (docs/mcap.md)\n"
      "\tsequence< string , 4 > names;\n"
      "    uint32 qs_dheader;  // XCDR2 DHEADER of `qs` (docs/mcap.md)\n"
      "    sequence<m::P> qs;\n"
      "    sequence<uint64> u;\n"
      "  };\n"
      "};\n";
  EXPECT_EQ(WithSequenceDheaders(in), want);
  EXPECT_EQ(WithSequenceDheaders("sequence<P> a;"),
            "uint32 a_dheader;  // XCDR2 DHEADER of `a` (docs/mcap.md)\nsequence<P> a;");
  EXPECT_EQ(WithSequenceDheaders(""), "");
}

TEST(RecordingIdl, StackSchema) {
  const std::string& got = StackRecordingIdl();
  std::string want = StackIdl();
  for (const char* name : {"motors", "sensors", "primitives"}) {
    const std::string decl = std::string("sequence<") +
                             (std::string(name) == "primitives" ? "Primitive" : "Channel") + "> " +
                             name + ";";
    const auto at = want.find(decl);
    ASSERT_NE(at, std::string::npos) << decl << " not in idl/iac.idl";
    want.insert(at, std::string("uint32 ") + name + "_dheader;  // XCDR2 DHEADER of `" + name +
                        "` (docs/mcap.md)\n    ");
  }
  EXPECT_EQ(got, want);
}

}  // namespace
