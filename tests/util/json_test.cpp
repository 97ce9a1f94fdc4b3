#include <functional>

#include <gtest/gtest.h>

#include "instamap/core/error.hpp"
#include "instamap/util/json.hpp"
#include "support/test_support.hpp"

namespace json = instamap::json;

TEST(Json, ParsesNestedDocument) {
  const auto v = json::parse(R"({"a": [1, 2.5, -3e2], "b": {"c": "x\ny\u00e9"}, "d": true, "e": null})");
  ASSERT_TRUE(v.isObject());
  const auto& a = v.at("a").asArray();
  ASSERT_EQ(a.size(), 3u);
  EXPECT_DOUBLE_EQ(a[1].asNumber(), 2.5);
  EXPECT_DOUBLE_EQ(a[2].asNumber(), -300.0);
  EXPECT_EQ(v.at("b").at("c").asString(), "x\ny\xC3\xA9");
  EXPECT_TRUE(v.at("d").asBool());
  EXPECT_TRUE(v.at("e").isNull());
  EXPECT_EQ(v.find("zzz"), nullptr);
}

TEST(Json, RoundTripKeepsOrderAndExactNumbers) {
  json::Value v;
  v.set("zeta", 0.1);
  v.set("alpha", json::Array{1, 2, 3});
  v.set("s", "quote\" back\\slash");
  const double third = 1.0 / 3.0;
  v.set("third", third);
  for (int indent : {-1, 0, 2}) {
    const auto back = json::parse(v.dump(indent));
    ASSERT_EQ(back.asObject().size(), 4u);
    EXPECT_EQ(back.asObject()[0].first, "zeta");
    EXPECT_EQ(back.at("third").asNumber(), third);  // shortest round-trip digits
    EXPECT_EQ(back.at("s").asString(), "quote\" back\\slash");
  }
}

TEST(Json, CopiesAreIndependent) {
  json::Value a;
  a.set("k", json::Array{1});
  json::Value b = a;
  b.set("k", json::Array{1, 2});
  EXPECT_EQ(a.at("k").asArray().size(), 1u);
  EXPECT_EQ(b.at("k").asArray().size(), 2u);
}

TEST(Json, ErrorsNameLineAndColumn) {
  try {
    json::parse("{\n  \"a\": [1, 2,, 3]\n}");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(json::parse("{\"a\": 1} trailing"), std::runtime_error);
  EXPECT_THROW(json::parse("[1, 2"), std::runtime_error);
  EXPECT_THROW(json::parse("\"unterminated"), std::runtime_error);
  EXPECT_THROW(json::parse("{\"a\": nul}"), std::runtime_error);
  EXPECT_THROW(json::parse("01x"), std::runtime_error);
}

TEST(Json, TypeMismatchThrows) {
  const auto v = json::parse(R"({"a": "text"})");
  EXPECT_THROW(v.at("a").asNumber(), std::runtime_error);
  EXPECT_THROW(v.at("missing"), std::runtime_error);
}

TEST(Json, ParseFileNamesTheFile) {
  instamap::test::TempDir tmp;
  instamap::test::writeText(tmp / "bad.json", "{\"a\": }");
  try {
    json::parseFile(tmp / "bad.json");
    FAIL() << "no exception";
  } catch (const instamap::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("invalid JSON"), std::string::npos);
  }
  EXPECT_THROW(json::parseFile(tmp / "absent.json"), instamap::InputError);
}

TEST(Json, DuplicateKeysAreErrorsNamingTheKey) {
  try {
    json::parse(R"({"score": 1, "mask": "a.png", "score": 2})");
    FAIL() << "duplicate key accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate key 'score'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("column 31"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(json::parse(R"({"a": {"x": 1}, "b": {"x": 2}})"));  // same key in different objects
}

TEST(Json, TypedGettersNameTheKey) {
  const auto v = json::parse(R"({"score": "high", "probs": [0.5, "x"], "names": ["a", 1], "n": 2})");
  auto msg = [&](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(msg([&] { v.numberAt("score"); }), "'score' must be a number");
  EXPECT_EQ(msg([&] { v.numbersAt("probs"); }), "'probs' must hold only numbers");
  EXPECT_EQ(msg([&] { v.stringsAt("names"); }), "'names' must hold only strings");
  EXPECT_EQ(msg([&] { v.arrayAt("n"); }), "'n' must be an array");
  EXPECT_EQ(msg([&] { v.stringAt("missing"); }), "missing key 'missing'");
  EXPECT_DOUBLE_EQ(v.numberAt("n"), 2.0);
}

TEST(Json, WholeNumbersAreWrittenAsIntegers) {
  json::Value v;
  v.set("capacity", 4000000);
  v.set("big", 9007199254740991.0);
  v.set("half", 0.5);
  v.set("tiny", 1e-7);
  v.set("huge", 1e300);
  EXPECT_EQ(v.dump(-1), R"({"capacity":4000000,"big":9007199254740991,"half":0.5,"tiny":1e-07,"huge":1e+300})");
  EXPECT_DOUBLE_EQ(json::parse(v.dump(-1)).numberAt("huge"), 1e300);
}
