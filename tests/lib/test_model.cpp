// The Processor (stages, thread safety) and Model (training, classification, file format) on
// small surfaces of revolution whose profiles combine a "function" head with a "style" base.
#include <cmath>
#include <set>
#include <thread>
#include <vector>

#include <doctest/doctest.h>

#include "support/resealed.h"
#include "turnstyle/base/bytes.h"
#include "turnstyle/base/parallel.h"
#include "turnstyle/decide/group.h"
#include "turnstyle/decide/model.h"
#include "turnstyle/pipeline/processor.h"
#include "turnstyle/shape/feature_blob.h"
#include "turnstyle/shape/outline.h"
#include "turnstyle/spectral/diffusion.h"
#include "turnstyle/synth/synthetic.h"

using namespace turnstyle;

namespace {

/// Style s: base width and stem thickness; function f: head shape (ball, cone, disc).
Mesh toy_piece(int style, int function, int angular = 48, double noise = 0.0, std::uint64_t seed = 1) {
  const double base = 0.8 + 0.25 * style, stem = 0.25 + 0.06 * style;
  std::vector<synth::ProfilePoint> p = {{0.0, 0.0}, {base, 0.0}, {base, 0.12}, {stem + 0.1, 0.3}, {stem, 0.5}, {stem, 0.9}};
  if (function == 0) {
    for (int i = 0; i <= 12; ++i) {
      const double a = -M_PI / 2 + M_PI * i / 12;
      p.push_back({0.35 * std::cos(a), 1.25 + 0.35 * std::sin(a)});
    }
  } else if (function == 1) {
    p.push_back({0.5, 1.0});
    p.push_back({0.0, 1.8});
  } else {
    p.push_back({0.7, 0.95});
    p.push_back({0.7, 1.1});
    p.push_back({0.0, 1.1});
  }
  p.back().radius = 0.0;
  Mesh m = synth::revolution_surface(p, angular, 120);
  if (noise > 0) m = synth::add_vertex_noise(m, noise, seed);
  return synth::transform_mesh(m, synth::random_similarity(seed + 17));
}

FeatureOptions quick_features() {
  FeatureOptions o;
  o.outline_samples = 64;
  o.descriptor_base_points = 200;
  o.descriptor_bins = 16;
  o.threads = 1;
  return o;
}

const char* kStyles[] = {"plain", "heavy", "wide"};
const char* kFunctions[] = {"pawn", "bishop", "rook"};

/// Features of toy_piece(s, f) for every style and function, on two threads: the training
/// scans (seed 1 + 3s + f, 48 segments) or their rescans (seed 100 + 3s + f, 44 segments:
/// another tessellation, noise and pose), in the order 3s + f. Computed once per test run
/// (features are a pure function of the mesh), since every case below trains on the same shapes.
const std::vector<ShapeFeatures>& toy_features(bool rescans) {
  static const auto compute = [](bool rescan) {
    const Processor p(quick_features());
    std::vector<ShapeFeatures> out(9);
    const Status st = parallel_for(9, 2, [&](std::size_t i) -> Status {
      const int s = static_cast<int>(i) / 3, f = static_cast<int>(i) % 3;
      TS_ASSIGN_OR_RETURN(out[i], p.features(toy_piece(s, f, rescan ? 44 : 48, 2e-3, (rescan ? 100 : 1) + i)));
      return Status();
    });
    REQUIRE_MESSAGE(st.ok(), st.message());
    return out;
  };
  static const std::vector<ShapeFeatures> training = compute(false), rescanned = compute(true);
  return rescans ? rescanned : training;
}

Model toy_model(MetricSet set) {
  std::vector<TrainingShape> shapes;
  for (int s = 0; s < 3; ++s) {
    for (int f = 0; f < 3; ++f) {
      shapes.push_back({std::string(kStyles[s]) + "/" + kFunctions[f] + ".glb", kStyles[s], kFunctions[f],
                        toy_features(false)[static_cast<std::size_t>(3 * s + f)]});
    }
  }
  auto model = train_model(std::move(shapes), quick_features(), {.metrics = set, .threads = 2});
  REQUIRE(model.ok());
  return std::move(*model);
}

}  // namespace

TEST_CASE("processor: every stage runs, timings are reported, and concurrent scans give identical results") {
  FeatureOptions o = quick_features();
  o.spectral = true;
  o.shape_dna_count = 10;
  const Processor p(o);
  const Mesh scan = toy_piece(1, 0, 40, 1e-3, 5);
  auto r = p.process(scan);
  REQUIRE(r.ok());
  REQUIRE(r->features.outline);
  CHECK(r->features.outline->rows() == 64);
  CHECK(r->features.symmetry_score > 0.8);
  REQUIRE(r->features.descriptors);
  CHECK(r->features.descriptors->bins == 16);
  REQUIRE(r->features.shape_dna);
  CHECK(r->features.shape_dna->size() == 10);
  REQUIRE(r->features.adf_signature);
  CHECK(r->features.adf_signature->size() == kAdfSignatureSize);
  REQUIRE(r->eigenbasis);
  CHECK(r->eigenbasis->zero_modes == 1);
  CHECK(r->timings.spectral > 0);
  CHECK(r->timings.total() >= r->timings.describe);
  CHECK(r->classification == nullptr);
  // Two threads on one Processor.
  Result<ProcessResult> a = Status(ErrorCode::kInternal, "not run"), b = a;
  std::thread ta([&] { a = p.process(scan); }), tb([&] { b = p.process(scan); });
  ta.join();
  tb.join();
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(*a->features.outline == *r->features.outline);
  CHECK(a->features.descriptors->first == b->features.descriptors->first);
  CHECK(*a->features.shape_dna == *b->features.shape_dna);
  // The stages one after another on one thread give the concurrent stages' answer, bit for bit.
  FeatureOptions serial = o;
  serial.threads = 1;
  auto one = Processor(serial).process(scan);
  REQUIRE(one.ok());
  CHECK(*one->features.outline == *r->features.outline);
  CHECK(one->features.symmetry_score == r->features.symmetry_score);
  CHECK(one->features.descriptors->first == r->features.descriptors->first);
  CHECK(one->features.descriptors->second == r->features.descriptors->second);
  CHECK(*one->features.shape_dna == *r->features.shape_dna);
  CHECK(*one->features.adf_signature == *r->features.adf_signature);
}

TEST_CASE("model: batch_matrices holds the model's D_f, each query's row on every side, and refuses a query without the model's features") {
  const Model model = toy_model(MetricSet::kAll);
  const std::vector<ShapeFeatures> queries = {toy_features(true)[0], toy_features(true)[4]};
  auto batch = batch_matrices(model, queries, 2);
  REQUIRE(batch.ok());
  const auto n = static_cast<Eigen::Index>(model.size());
  REQUIRE(batch->combined.rows() == n + 2);
  CHECK(batch->combined.topLeftCorner(n, n) == model.combined);
  CHECK(batch->combined == batch->combined.transpose());
  // A query's row is classify's distances to the model's shapes.
  for (std::size_t q = 0; q < queries.size(); ++q) {
    auto c = classify(model, queries[q]);
    REQUIRE(c.ok());
    const Eigen::VectorXd row = batch->combined.row(n + static_cast<Eigen::Index>(q)).head(n).transpose();
    CHECK((row - c->distances).cwiseAbs().maxCoeff() < 1e-12);
  }
  // A side learned has its own matrix; one not learned reads D_f.
  CHECK((batch->function.size() > 0) == model.label_metric.function.learned);
  CHECK((batch->style.size() > 0) == model.label_metric.style.learned);
  if (!model.label_metric.function.learned) CHECK(&batch->function_side() == &batch->combined);

  std::vector<ShapeFeatures> missing = queries;
  missing[1].descriptors.reset();
  const Status refused = batch_matrices(model, missing, 2).status();
  CHECK(refused.code() == ErrorCode::kInvalidArgument);
  CHECK(refused.message().find("query 1") != std::string::npos);
  auto empty = batch_matrices(model, {}, 2);
  REQUIRE(empty.ok());
  CHECK(empty->combined == model.combined);
}

TEST_CASE("model: train_model hands back the per-metric matrices training_metrics computes") {
  std::vector<TrainingShape> shapes;
  for (int s = 0; s < 3; ++s) {
    for (int f = 0; f < 3; ++f) {
      shapes.push_back({std::string(kStyles[s]) + "/" + kFunctions[f] + ".glb", kStyles[s], kFunctions[f],
                        toy_features(false)[static_cast<std::size_t>(3 * s + f)]});
    }
  }
  std::vector<Eigen::MatrixXd> metrics;
  auto model = train_model(std::move(shapes), quick_features(), {.metrics = MetricSet::kAll, .threads = 2}, &metrics);
  REQUIRE(model.ok());
  auto again = training_metrics(*model, 1);
  REQUIRE(again.ok());
  REQUIRE(metrics.size() == model->metric_names.size());
  for (std::size_t k = 0; k < metrics.size(); ++k) CHECK(metrics[k] == (*again)[k]);
  CHECK(combine_metrics(metrics, model->weights).value() == model->combined);
}

TEST_CASE("processor: the spectral stage of a two-part piece skips a zero eigenvalue per part — two equal spheres have each sphere eigenvalue twice") {
  // Two unit spheres that overlap in space but share no vertex (a CAD piece's parts): the
  // spectrum is the sphere's, every eigenvalue twice, on twice the area. ShapeDNA λ·A/4π:
  // l = 1 (λ = 2, multiplicity 3) gives 4 six times, then l = 2 (λ = 6) 12.
  Mesh second = synth::icosphere(4);
  second.positions.col(0).array() += 0.9;
  const Mesh two = concatenate(synth::icosphere(4), second);
  FeatureOptions o = quick_features();
  o.outline = o.descriptors = false;
  o.spectral = true;
  o.shape_dna_count = 8;
  auto r = Processor(o).process(two);
  REQUIRE(r.ok());
  REQUIRE(r->eigenbasis);
  CHECK(r->eigenbasis->zero_modes == 2);
  REQUIRE(r->features.shape_dna);
  const Eigen::VectorXd& dna = *r->features.shape_dna;
  REQUIRE(dna.size() == 8);
  for (Eigen::Index i = 0; i < 6; ++i) CHECK(dna(i) == doctest::Approx(4.0).epsilon(0.03));
  for (Eigen::Index i = 6; i < 8; ++i) CHECK(dna(i) == doctest::Approx(12.0).epsilon(0.03));
}

TEST_CASE("processor: the prepare stage drops detached debris and refuses an empty mesh") {
  Mesh two = toy_piece(0, 0);
  const Mesh debris = synth::transform_mesh(synth::icosphere(1), {Eigen::Matrix3d::Identity(), Eigen::Vector3d(30, 0, 0), 0.05});
  const Eigen::Index n = two.num_vertices();
  two.positions.conservativeResize(n + debris.num_vertices(), 3);
  two.positions.bottomRows(debris.num_vertices()) = debris.positions;
  const Eigen::Index f = two.num_faces();
  two.triangles.conservativeResize(f + debris.num_faces(), 3);
  two.triangles.bottomRows(debris.num_faces()) = debris.triangles.array() + static_cast<std::int32_t>(n);
  std::vector<std::string> actions;
  auto prepared = prepare_mesh(two, &actions);
  REQUIRE(prepared.ok());
  CHECK(prepared->num_faces() == f);
  CHECK_FALSE(actions.empty());
  CHECK_FALSE(prepare_mesh(Mesh{}).ok());
  CHECK_FALSE(Processor(quick_features()).process(Mesh{}).ok());
}

TEST_CASE("model: queries are labelled by style and function — save → load gives identical decisions") {
  for (MetricSet set : {MetricSet::kOutline, MetricSet::kDescriptors, MetricSet::kAll}) {
    const std::string set_name = metric_set_name(set);
    CAPTURE(set_name);
    const Model model = toy_model(set);
    CHECK(model.size() == 9);
    CHECK(model.style_names.size() == 3);
    CHECK(model.combined.rows() == 9);
    CHECK(model.weights.consistency_defined);
    CHECK((model.combined - model.combined.transpose()).cwiseAbs().maxCoeff() < 1e-12);
    // The Processor with the model classifies a scan as classify() does its features.
    const auto shared = std::make_shared<const Model>(model);
    const Processor p(shared);
    CHECK(p.options() == quick_features());
    auto processed = p.process(toy_piece(1, 2, 44, 2e-3, 100 + 5));
    REQUIRE(processed.ok());
    REQUIRE(processed->classification);
    auto direct = classify(model, toy_features(true)[5]);
    REQUIRE(direct.ok());
    CHECK(processed->classification->style == direct->style);
    CHECK(processed->classification->function == direct->function);
    CHECK(processed->classification->likelihoods.style == direct->likelihoods.style);
    // Rescanned copies: another tessellation, noise and pose.
    int right_style = 0, right_function = 0, nearest_right = 0;
    for (int s = 0; s < 3; ++s) {
      for (int f = 0; f < 3; ++f) {
        const ShapeFeatures& rescan = toy_features(true)[static_cast<std::size_t>(3 * s + f)];
        auto r = classify(model, rescan);
        REQUIRE(r.ok());
        right_style += r->style == s;
        right_function += r->function == f;
        auto d = combined_distances(model, rescan);
        REQUIRE(d.ok());
        Eigen::Index nearest = 0;
        d->minCoeff(&nearest);
        nearest_right += nearest == 3 * s + f;
      }
    }
    MESSAGE(set_name, ": style ", right_style, "/9, function ", right_function, "/9, nearest ", nearest_right, "/9");
    // D_f finds the rescanned shape's original; the likelihoods (which take the mean + max over
    // function groups, not the nearest shape) do better than chance (3/9) on the weaker 3D
    // signal of these small toy pieces and all but perfectly with outlines.
    CHECK(nearest_right >= 8);
    CHECK(right_function >= (set == MetricSet::kOutline ? 9 : 6));
    CHECK(right_style >= (set == MetricSet::kOutline ? 8 : 5));
    const std::vector<std::uint8_t> bytes = serialize(model);
    auto loaded = deserialize_model(bytes);
    REQUIRE_MESSAGE(loaded.ok(), loaded.status().message());
    CHECK(loaded->combined == model.combined);
    CHECK(loaded->paths == model.paths);
    FeatureOptions stored = loaded->features;
    stored.threads = model.features.threads;  // a run-time setting, not stored
    CHECK(stored == model.features);
    Processor features_only(quick_features());
    auto q = features_only.features(toy_piece(2, 1, 44, 2e-3, 9));
    REQUIRE(q.ok());
    auto c1 = classify(model, *q), c2 = classify(*loaded, *q);
    REQUIRE(c1.ok());
    REQUIRE(c2.ok());
    CHECK(c1->likelihoods.style == c2->likelihoods.style);
    CHECK(c1->likelihoods.function == c2->likelihoods.function);
    CHECK(serialize(*loaded) == bytes);
    // Three styles × three functions give both sides of the label metric triples to learn from;
    // the file keeps them, and classify reads them for each side.
    CHECK(model.label_metric.function.learned);
    CHECK(model.label_metric.style.learned);
    CHECK(loaded->label_metric.function.weight == model.label_metric.function.weight);
    CHECK(loaded->label_metric.style.weight == model.label_metric.style.weight);
    CHECK(loaded->function_combined == model.function_combined);
    CHECK(c1->function_distances != c1->distances);
    CHECK(c1->style_distances != c1->function_distances);
  }
}

TEST_CASE("model: a group's multi-step sort reads the learned function and style metrics as sort_with_model does") {
  const Model model = toy_model(MetricSet::kAll);
  REQUIRE(model.label_metric.learned());
  // The rescans of the "wide" set as a new, unnamed group: one member per function.
  std::vector<ShapeFeatures> queries;
  std::vector<GroupMember> members;
  for (int f = 0; f < 3; ++f) {
    queries.push_back(toy_features(true)[static_cast<std::size_t>(6 + f)]);
    auto c = classify(model, queries.back());
    REQUIRE(c.ok());
    members.push_back({queries.back(), *c, {}});
  }
  GroupSortOptions options;
  options.style = "rescans";
  options.sort.multistep = true;
  auto group = sort_group(model, members, options);
  REQUIRE_MESSAGE(group.ok(), group.status().message());
  const std::vector<std::string> styles(3, "rescans"), functions(3, "");
  auto batch = sort_with_model(model, queries, styles, functions, true, 2);
  REQUIRE(batch.ok());
  for (std::size_t i = 0; i < members.size(); ++i) {
    CHECK(group->labels[i] == batch->sorted.labels[model.size() + i]);
    CHECK(group->cost[i] == doctest::Approx(batch->sorted.cost[model.size() + i]));
  }
  CHECK(group->steps == batch->sorted.steps);
}

TEST_CASE("model: one set plus one function known learn no label metric, and a prior model's is carried to both sides") {
  // The chess protocol's training set of the toy sets: the first set whole, the first
  // function of the others — one reference group per side, so nothing is learned from it.
  std::vector<TrainingShape> shapes;
  for (int s = 0; s < 3; ++s) {
    for (int f = 0; f < 3; ++f) {
      if (s != 0 && f != 0) continue;
      shapes.push_back({std::string(kStyles[s]) + "/" + kFunctions[f] + ".glb", kStyles[s], kFunctions[f],
                        toy_features(true)[static_cast<std::size_t>(3 * s + f)]});
    }
  }
  std::vector<Eigen::MatrixXd> metrics;
  auto model = train_model(shapes, quick_features(), {.metrics = MetricSet::kAll, .threads = 2}, &metrics);
  REQUIRE(model.ok());
  REQUIRE_FALSE(model->label_metric.learned());
  const Model prior = toy_model(MetricSet::kAll);
  REQUIRE(prior.label_metric.function.learned);
  REQUIRE(prior.label_metric.style.learned);
  Model carried = *model;
  auto sides = carry_model_label_metric(carried, metrics, prior);
  REQUIRE(sides.ok());
  CHECK(sides->function);
  CHECK(sides->style);
  auto expected = carry_label_metric(prior.label_metric, prior.weights.sigma, metrics, model->weights);
  REQUIRE(expected.ok());
  CHECK(carried.label_metric.function.learned);
  CHECK(carried.label_metric.style.learned);
  CHECK(carried.label_metric.function.carried);
  CHECK(carried.label_metric.style.carried);
  CHECK_FALSE(prior.label_metric.function.carried);
  CHECK(carried.label_metric.function.weight == expected->function.weight);
  CHECK(carried.label_metric.style.weight == expected->style.weight);
  CHECK(carried.function_combined == side_distances(metrics, expected->function).value());
  CHECK(carried.style_combined == side_distances(metrics, expected->style).value());
  CHECK(carried.function_combined != model->function_combined);
  // Saved and loaded, the model keeps the carried metric.
  auto loaded = deserialize_model(serialize(carried));
  REQUIRE(loaded.ok());
  CHECK(loaded->label_metric.function.weight == carried.label_metric.function.weight);
  CHECK(loaded->label_metric.function.carried);
  CHECK(loaded->label_metric.style.carried);
  auto plain = deserialize_model(serialize(prior));
  REQUIRE(plain.ok());
  CHECK(plain->label_metric.function.learned);
  CHECK_FALSE(plain->label_metric.function.carried);
  // Version 5 had no carried sides: such a file claiming them is refused.
  CHECK(deserialize_model(test::with_version(serialize(carried), 5)).status().code() == ErrorCode::kParseError);
  CHECK(deserialize_model(test::with_version(serialize(prior), 5)).ok());
  // A prior of other metrics, or one that learned nothing, is refused and changes nothing.
  Model refused = *model;
  CHECK(carry_model_label_metric(refused, metrics, toy_model(MetricSet::kOutline)).status().code() == ErrorCode::kInvalidArgument);
  CHECK(carry_model_label_metric(refused, metrics, *model).status().code() == ErrorCode::kInvalidArgument);
  CHECK_FALSE(refused.label_metric.learned());
}

TEST_CASE("model file: corrupted, truncated, wrong-version and wrong-magic files are refused with a message") {
  const Model model = toy_model(MetricSet::kOutline);
  const std::vector<std::uint8_t> good = serialize(model);
  std::vector<std::uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x10;
  auto r = deserialize_model(flipped);
  CHECK(r.status().code() == ErrorCode::kCorrupted);
  CHECK(r.status().message().find("checksum") != std::string::npos);
  for (std::size_t cut : {std::size_t{0}, std::size_t{3}, std::size_t{8}, good.size() / 3, good.size() - 1}) {
    CAPTURE(cut);
    CHECK_FALSE(deserialize_model(std::span(good).first(cut)).ok());
  }
  std::vector<std::uint8_t> version = good;
  version[4] = 99;
  CHECK(deserialize_model(version).status().code() == ErrorCode::kUnsupported);
  std::vector<std::uint8_t> magic = good;
  magic[0] = 'X';
  CHECK(deserialize_model(magic).status().code() == ErrorCode::kParseError);
  CHECK(model.style_id("heavy").value() == 1);
  CHECK(model.style_id("").value() == kUnknownLabel);
  CHECK(model.function_id("knight").status().code() == ErrorCode::kNotFound);
}

TEST_CASE("model: the outline metrics — height+width adds the CTIW at unit width, a version 1 file reads as unit height") {
  // unit_width_curve: the widest radius becomes 1, the shape is kept.
  Curve c(3, 2);
  c << 0, 0, 2, 0.5, 0, 1;
  const auto w = unit_width_curve(c);
  REQUIRE(w.ok());
  CHECK(w->col(0).maxCoeff() == doctest::Approx(1.0));
  CHECK((*w)(1, 1) == doctest::Approx(0.25));
  CHECK((*w)(2, 1) == doctest::Approx(0.5));
  CHECK(unit_width_curve(Curve::Zero(3, 2)).status().code() == ErrorCode::kDegenerateInput);
  CHECK_FALSE(unit_width_curve(Curve::Zero(3, 3)).ok());

  const Model both = toy_model(MetricSet::kOutline);
  CHECK(both.outline_metrics == OutlineMetrics::kHeightAndWidth);
  CHECK(both.metric_names == std::vector<std::string>{"outline_ctiw", "outline_ctiw_width"});
  std::vector<TrainingShape> shapes;
  for (int i = 0; i < 9; ++i) shapes.push_back({"s" + std::to_string(i), kStyles[i / 3], kFunctions[i % 3], toy_features(false)[static_cast<std::size_t>(i)]});
  FeatureOptions outline_only = quick_features();
  outline_only.descriptors = false;  // an older file is read only without 3D descriptors
  auto height = train_model(shapes, outline_only, {.metrics = MetricSet::kOutline, .threads = 2, .outline = OutlineMetrics::kUnitHeight});
  REQUIRE(height.ok());
  CHECK(height->metric_names == std::vector<std::string>{"outline_ctiw"});
  // The unit-height metric is the same in both models; the width metric is another one.
  auto m_both = metric_distances(both, toy_features(true)[4]);
  auto m_height = metric_distances(*height, toy_features(true)[4]);
  REQUIRE(m_both.ok());
  REQUIRE(m_height.ok());
  REQUIRE(m_both->rows() == 2);
  REQUIRE(m_height->rows() == 1);
  CHECK((m_both->row(0) - m_height->row(0)).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((m_both->row(1) - m_both->row(0)).cwiseAbs().maxCoeff() > 1e-3);
  auto parsed = parse_outline_metrics("height+width");
  REQUIRE(parsed.ok());
  CHECK(*parsed == OutlineMetrics::kHeightAndWidth);
  CHECK(parse_outline_metrics("width").status().code() == ErrorCode::kInvalidArgument);

  // A file written before the outline metrics were stored (version 1: no field after the
  // metric set) is read as the thesis's unit height, and decides as that model does.
  // (A file before version 5 holds no label metric: the model written with none learned, its
  // four-byte "no side learned" field before the checksum removed.)
  Model plain = *height;
  plain.label_metric = fallback_label_metric(plain.weights);
  plain.function_combined = plain.style_combined = plain.combined;
  std::vector<std::uint8_t> bytes = serialize(plain);
  bytes.erase(bytes.end() - 8, bytes.end() - 4);
  ByteWriter options;
  write_feature_options(options, height->features);
  const std::size_t field = 4 + 4 + options.take().size() + 4;  // magic, version, options, metric set
  REQUIRE(bytes[4] == Model::kVersion);
  bytes[4] = 1;
  bytes.erase(bytes.begin() + static_cast<std::ptrdiff_t>(field), bytes.begin() + static_cast<std::ptrdiff_t>(field + 4));
  auto old = deserialize_model(test::resealed(bytes));
  REQUIRE_MESSAGE(old.ok(), old.status().message());
  CHECK(old->outline_metrics == OutlineMetrics::kUnitHeight);
  CHECK(old->metric_names == height->metric_names);
  CHECK(old->combined == height->combined);
  auto a = classify(*old, toy_features(true)[4]), b = classify(plain, toy_features(true)[4]);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a->likelihoods.function == b->likelihoods.function);

  // A version 2 file (same layout) whose options include the 3D descriptors holds histograms
  // sampled before DescriptorSet version 2: refused, not compared with this build's.
  REQUIRE(both.features.descriptors);
  const Status refused = deserialize_model(test::with_version(serialize(both), 2)).status();
  CHECK(refused.code() == ErrorCode::kUnsupported);
  CHECK(refused.message().find("model: version 2 holds 3D descriptors") != std::string::npos);
}

TEST_CASE("model: the spectral set — ShapeDNA and the ADF signature alone, one family each, older spectral files refused") {
  FeatureOptions o = metric_feature_options(MetricSet::kSpectral, false);
  CHECK_FALSE(o.outline);
  CHECK_FALSE(o.descriptors);
  CHECK(o.spectral);
  CHECK(parse_metric_set("spectral").value() == MetricSet::kSpectral);
  CHECK(metric_names(MetricSet::kSpectral, o, OutlineMetrics::kHeightAndWidth) == std::vector<std::string>{"shape_dna", "adf_signature"});
  CHECK(metric_names(MetricSet::kOutline, o, OutlineMetrics::kUnitHeight) == std::vector<std::string>{"outline_ctiw"});
  const std::vector<std::string> all = metric_names(MetricSet::kAll, o, OutlineMetrics::kHeightAndWidth);
  REQUIRE(all.size() == 2 + kDescriptorCount + 2);
  CHECK(all[all.size() - 2] == "shape_dna");
  CHECK(all.back() == "adf_signature");
  const std::vector<int> families = metric_families(all);
  CHECK(families[0] == families[1]);  // the two outline CTIWs
  std::set<int> curvature_min, slippage_eig3;  // one kind of local descriptor at every radius
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].rfind("curvature_min@", 0) == 0) curvature_min.insert(families[i]);
    if (all[i].rfind("slippage_eig3@", 0) == 0) slippage_eig3.insert(families[i]);
  }
  CHECK(curvature_min.size() == 1);
  CHECK(slippage_eig3.size() == 1);
  CHECK(*curvature_min.begin() != *slippage_eig3.begin());
  const std::set<int> distinct(families.begin(), families.end());
  CHECK(distinct.size() == 1 + 17 + 3);  // outline, the 17 local kinds (5 at four radii, 12 at three), D2, ShapeDNA, ADF signature
  CHECK(metric_families({"d2", "shape_dna"}) == std::vector<int>{0, 1});

  // Trained on the nine toy pieces' spectral features alone: with one style and all functions
  // no TCF is defined, so each metric weighs exp(−2) / σ; save → load decides alike.
  o.shape_dna_count = 10;
  o.threads = 1;
  const Processor p(o);
  std::vector<TrainingShape> shapes;
  for (int f = 0; f < 3; ++f) {
    auto features = p.features(toy_piece(0, f));
    REQUIRE(features.ok());
    CHECK_FALSE(features->outline);
    CHECK_FALSE(features->descriptors);
    shapes.push_back({kFunctions[f], kStyles[0], kFunctions[f], std::move(*features)});
  }
  std::vector<TrainingShape> missing = shapes;
  missing[1].features.adf_signature.reset();
  const Status refused = train_model(missing, o, {.metrics = MetricSet::kSpectral}).status();
  CHECK(refused.message().find("no ADF signature") != std::string::npos);
  auto model = train_model(shapes, o, {.metrics = MetricSet::kSpectral, .threads = 1});
  REQUIRE_MESSAGE(model.ok(), model.status().message());
  CHECK(model->metric_names.size() == 2);
  CHECK_FALSE(model->weights.consistency_defined);
  CHECK(model->weights.weight(1) == doctest::Approx(std::exp(-2.0) / model->weights.sigma(1)));
  auto query = p.features(toy_piece(0, 2, 44, 2e-3, 7));
  REQUIRE(query.ok());
  auto c = classify(*model, *query);
  REQUIRE(c.ok());
  CHECK(c->function == 2);
  const std::vector<std::uint8_t> bytes = serialize(*model);
  auto loaded = deserialize_model(bytes);
  REQUIRE_MESSAGE(loaded.ok(), loaded.status().message());
  CHECK(loaded->metric_set == MetricSet::kSpectral);
  CHECK(loaded->combined == model->combined);
  // A version 3 file (no ADF signature in the spectral block) with spectral features is refused.
  const Status old = deserialize_model(test::with_version(bytes, 3)).status();
  CHECK(old.code() == ErrorCode::kUnsupported);
  CHECK(old.message().find("model: version 3 holds spectral features without the ADF signature") != std::string::npos);
}

TEST_CASE("model: training refuses unlabelled shapes, duplicate labels and missing features") {
  Processor p(quick_features());
  auto f = p.features(toy_piece(0, 0)), g = p.features(toy_piece(1, 2));
  REQUIRE(f.ok());
  REQUIRE(g.ok());
  std::vector<TrainingShape> shapes = {{"a", "s", "f", *f}, {"b", "", "f", *g}};
  CHECK(train_model(shapes, quick_features()).status().code() == ErrorCode::kInvalidArgument);
  shapes[1].style = "s";
  CHECK(train_model(shapes, quick_features()).status().message().find("share the label") != std::string::npos);
  shapes[1].style = "t";
  shapes[1].features.outline.reset();
  CHECK(train_model(shapes, quick_features(), {.metrics = MetricSet::kOutline}).status().message().find("outline") != std::string::npos);
  auto without_outline = train_model(shapes, quick_features(), {.metrics = MetricSet::kDescriptors});
  CHECK_MESSAGE(without_outline.ok(), without_outline.status().message());
  CHECK(train_model({shapes[0]}, quick_features()).status().code() == ErrorCode::kInvalidArgument);
  CHECK(parse_metric_set("3d").value() == MetricSet::kDescriptors);
  CHECK_FALSE(parse_metric_set("2d").ok());
}
