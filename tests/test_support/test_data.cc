#include "test_data.h"

#include <random>

namespace hair::test {

TempDir::TempDir() {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  for (;;) {
    path_ = base / ("hairdeform_test_" + std::to_string(rd()));
    if (std::filesystem::create_directory(path_)) break;
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void expect_same_geometry(const io::Geometry& a, const io::Geometry& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.points_num(), b.points_num());
  EXPECT_EQ(a.vertex_points, b.vertex_points);
  EXPECT_EQ(a.prim_offsets, b.prim_offsets);
  EXPECT_EQ(a.prim_closed, b.prim_closed);
  for (AttrDomain d :
       {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
    const AttributeSet& sa = a.attributes(d);
    const AttributeSet& sb = b.attributes(d);
    ASSERT_EQ(sa.all().size(), sb.all().size()) << domain_name(d) << " attribute count";
    for (const Attribute& attr : sa.all()) {
      const Attribute* other = sb.find(attr.name());
      ASSERT_NE(other, nullptr) << domain_name(d) << " attribute '" << attr.name() << "' missing";
      EXPECT_TRUE(attr.same_values(*other))
          << domain_name(d) << " attribute '" << attr.name() << "' differs";
    }
  }
  ASSERT_EQ(a.index_pairs.size(), b.index_pairs.size()) << "indexpair attribute count";
  for (std::size_t i = 0; i < a.index_pairs.size(); ++i) {
    const io::IndexPairAttribute& x = a.index_pairs[i];
    const io::IndexPairAttribute& y = b.index_pairs[i];
    SCOPED_TRACE("indexpair attribute '" + x.name + "'");
    EXPECT_EQ(x.domain, y.domain);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.scope, y.scope);
    EXPECT_EQ(x.entries, y.entries);
    EXPECT_EQ(x.value_size, y.value_size);
    EXPECT_EQ(x.index_default, y.index_default);
    EXPECT_EQ(x.value_default, y.value_default);
    EXPECT_TRUE(x.index.same_values(y.index)) << "indices differ";
    EXPECT_TRUE(x.value.same_values(y.value)) << "values differ";
    EXPECT_EQ(x.objects, y.objects);
    ASSERT_EQ(x.properties.size(), y.properties.size());
    for (std::size_t k = 0; k < x.properties.size(); ++k) {
      EXPECT_TRUE(x.properties[k].values.same_values(y.properties[k].values))
          << "property '" << x.properties[k].values.name() << "' differs";
      EXPECT_EQ(x.properties[k].values.defaults(), y.properties[k].values.defaults());
      EXPECT_EQ(x.properties[k].string_defaults, y.properties[k].string_defaults);
    }
  }
  ASSERT_EQ(a.groups.size(), b.groups.size());
  for (std::size_t i = 0; i < a.groups.size(); ++i) {
    EXPECT_EQ(a.groups[i].name, b.groups[i].name);
    EXPECT_EQ(a.groups[i].domain, b.groups[i].domain);
    EXPECT_EQ(a.groups[i].members, b.groups[i].members) << "group " << a.groups[i].name;
  }
}

}  // namespace hair::test
