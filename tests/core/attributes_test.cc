#include "hair/attributes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <type_traits>

namespace hair {
namespace {

TEST(Attributes, AddFindRemoveKeepOrder) {
  AttributeSet set(3);
  set.add("a", AttrType::Float32, 3);
  set.add("b", AttrType::Int32, 1);
  set.add("c", AttrType::String, 1);
  ASSERT_EQ(set.all().size(), 3u);
  EXPECT_EQ(set.all()[1].name(), "b");
  EXPECT_EQ(set.find("a")->values<float>().size(), 9u);
  EXPECT_TRUE(set.remove("b"));
  EXPECT_FALSE(set.remove("b"));
  EXPECT_EQ(set.all()[1].name(), "c");
  EXPECT_THROW(set.add("a", AttrType::Float32, 1), ContractError);
}

TEST(Attributes, VisitNumericPassesTheStoredTypeAndRefusesStrings) {
  AttributeSet set(2);
  set.add("i", AttrType::Int32, 1).set_values<std::int32_t>({3, -4});
  set.add("d", AttrType::Float64, 1).set_values<double>({0.5, 2.5});
  set.add("s", AttrType::String, 1);
  double sum = 0.0;
  visit_numeric(*set.find("i"), [&](auto values) {
    EXPECT_TRUE((std::is_same_v<typename decltype(values)::element_type, const std::int32_t>));
    for (const auto v : values) sum += v;
  });
  EXPECT_EQ(sum, -1.0);
  visit_numeric(*set.find("d"), [&](auto values) {
    EXPECT_TRUE((std::is_same_v<typename decltype(values)::element_type, const double>));
    for (const auto v : values) sum += v;
  });
  EXPECT_EQ(sum, 2.0);
  EXPECT_THROW(visit_numeric(*set.find("s"), [](auto) {}), ContractError);
}

TEST(Attributes, WrongTypeAccessIsAContractError) {
  Attribute a("x", AttrType::Int32, 1, false, 2);
  EXPECT_THROW(a.values<float>(), ContractError);
  EXPECT_NO_THROW(a.values<std::int32_t>());
}

TEST(Attributes, GrowingFillsDefaultsPerComponent) {
  Attribute a("Cd", AttrType::Float32, 3, false, 1);
  a.set_defaults({0.25, 0.5});  // shorter than the tuple: the last repeats
  a.resize(3);
  const auto v = a.values<float>();
  EXPECT_EQ(v[0], 0.0f);  // the existing element keeps its value
  EXPECT_EQ(v[3], 0.25f);
  EXPECT_EQ(v[4], 0.5f);
  EXPECT_EQ(v[5], 0.5f);
  EXPECT_EQ(v[8], 0.5f);
}

TEST(Attributes, ArrayAttributesHoldVariableLengths) {
  Attribute guides("guides", AttrType::Int32, 1, true, 3);
  guides.set_arrays<std::int32_t>({0, 2, 2, 3}, {4, 7, 9});
  EXPECT_EQ(guides.array_offsets()[1], 2);
  EXPECT_EQ(guides.values<std::int32_t>()[2], 9);
  // Offsets that do not end at the value count are rejected.
  EXPECT_THROW(guides.set_arrays<std::int32_t>({0, 1, 1, 1}, {1, 2}), ContractError);
  const Attribute picked = guides.gather(std::vector<std::int64_t>{2, 0});
  ASSERT_EQ(picked.size(), 2);
  EXPECT_EQ(std::vector<std::int64_t>(picked.array_offsets().begin(), picked.array_offsets().end()),
            (std::vector<std::int64_t>{0, 1, 3}));
  EXPECT_EQ(picked.values<std::int32_t>()[0], 9);
  EXPECT_EQ(picked.values<std::int32_t>()[2], 7);
}

TEST(Attributes, SameValuesIsBitExactAndTreatsNanAsEqual) {
  Attribute a("w", AttrType::Float32, 1, false, 2);
  a.set_values<float>({NAN, 1.0f});
  Attribute b = a;
  EXPECT_TRUE(a.same_values(b));
  b.values_for_write<float>()[1] = std::nextafter(1.0f, 2.0f);
  EXPECT_FALSE(a.same_values(b));
  Attribute c = a;
  c.set_qualifier("vector");
  EXPECT_FALSE(a.same_values(c));
}

}  // namespace
}  // namespace hair
