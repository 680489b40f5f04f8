#include "turnstyle/shape/feature_blob.h"

#include <string>

#include "turnstyle/shape/descriptors.h"
#include "turnstyle/spectral/diffusion.h"

namespace turnstyle {

void write_feature_options(ByteWriter& w, const FeatureOptions& f) {
  w.u32(f.outline), w.u32(f.descriptors), w.u32(f.spectral);
  w.i32(f.outline_samples), w.i32(f.ctiw_resolution), w.i32(f.shape_dna_count);
  w.i32(f.descriptor_base_points), w.i32(f.descriptor_bins), w.u64(f.seed);
}

Result<FeatureOptions> read_feature_options(ByteReader& r) {
  FeatureOptions f;
  TS_ASSIGN_OR_RETURN(f.outline, r.flag("outline option"));
  TS_ASSIGN_OR_RETURN(f.descriptors, r.flag("descriptor option"));
  TS_ASSIGN_OR_RETURN(f.spectral, r.flag("spectral option"));
  TS_ASSIGN_OR_RETURN(f.outline_samples, r.i32("outline samples"));
  TS_ASSIGN_OR_RETURN(f.ctiw_resolution, r.i32("CTIW resolution"));
  TS_ASSIGN_OR_RETURN(f.shape_dna_count, r.i32("ShapeDNA count"));
  TS_ASSIGN_OR_RETURN(f.descriptor_base_points, r.i32("base points"));
  TS_ASSIGN_OR_RETURN(f.descriptor_bins, r.i32("bins"));
  TS_ASSIGN_OR_RETURN(f.seed, r.u64("seed"));
  if (f.outline_samples < 2 || f.outline_samples > 65536 || f.ctiw_resolution < 0 || f.ctiw_resolution > 64 || f.shape_dna_count < 1 ||
      f.shape_dna_count > 4096 || f.descriptor_base_points < 1 || f.descriptor_bins < 2 || f.descriptor_bins > 4096) {
    return Status(ErrorCode::kParseError, "feature options out of range");
  }
  return f;
}

void write_format_header(ByteWriter& w, const FormatVersions& format, const FeatureOptions& options) {
  w.magic(format.magic);
  w.u32(format.current);
  write_feature_options(w, options);
}

Result<std::uint32_t> read_format_header(ByteReader& r, const FormatVersions& format, FeatureOptions& options) {
  const std::string name = format.name;
  TS_RETURN_IF_ERROR(r.magic(format.magic));
  TS_ASSIGN_OR_RETURN(std::uint32_t version, r.u32("version"));
  if (version < 1 || version > format.current) {
    return Status(ErrorCode::kUnsupported,
                  name + ": version " + std::to_string(version) + " (this build reads 1 to " + std::to_string(format.current) + ")");
  }
  TS_RETURN_IF_ERROR(r.verify_crc());
  TS_ASSIGN_OR_RETURN(options, read_feature_options(r));
  const std::string older = name + ": version " + std::to_string(version) + " holds ";
  if (version < format.descriptors_since && options.descriptors) {
    return Status(ErrorCode::kUnsupported, older + "3D descriptors sampled by an older build; compute its features again");
  }
  if (version < format.spectral_since && options.spectral) {
    return Status(ErrorCode::kUnsupported, older + "spectral features without the ADF signature; compute its features again");
  }
  return version;
}

void write_shape_features(ByteWriter& w, const ShapeFeatures& f) {
  w.u32(f.outline ? 1 : 0);
  if (f.outline) w.matrix(*f.outline);
  w.f64(f.symmetry_score);
  w.u32(f.descriptors ? 1 : 0);
  if (f.descriptors) {
    w.matrix(f.descriptors->first);
    w.matrix(f.descriptors->second);
  }
  w.u32(f.shape_dna ? 1 : 0);
  if (f.shape_dna) {
    w.vector(*f.shape_dna);
    w.vector(f.adf_signature ? *f.adf_signature : Eigen::VectorXd());  // the spectral block: ShapeDNA, then the ADF signature
  }
}

Result<ShapeFeatures> read_shape_features(ByteReader& r, const FeatureOptions& o) {
  ShapeFeatures f;
  TS_ASSIGN_OR_RETURN(bool has_outline, r.flag("outline flag"));
  if (has_outline) {
    TS_ASSIGN_OR_RETURN(Eigen::MatrixXd curve, r.matrix("outline", 2 * 65536));
    if (curve.cols() != 2) return Status(ErrorCode::kParseError, "features: outline points are not 2D");
    f.outline = std::move(curve);
  }
  TS_ASSIGN_OR_RETURN(f.symmetry_score, r.f64("symmetry score"));
  TS_ASSIGN_OR_RETURN(bool has_descriptors, r.flag("descriptor flag"));
  if (has_descriptors) {
    DescriptorSet set;
    set.bins = o.descriptor_bins;
    TS_ASSIGN_OR_RETURN(set.first, r.matrix("descriptor histograms", kDescriptorCount * 4096));
    TS_ASSIGN_OR_RETURN(set.second, r.matrix("descriptor histograms", kDescriptorCount * 4096));
    if (set.first.rows() != kDescriptorCount || set.first.cols() != o.descriptor_bins || set.second.rows() != set.first.rows() ||
        set.second.cols() != set.first.cols()) {
      return Status(ErrorCode::kParseError, "descriptor histograms of the wrong shape");
    }
    f.descriptors = std::move(set);
  }
  TS_ASSIGN_OR_RETURN(bool has_dna, r.flag("ShapeDNA flag"));
  if (has_dna) {
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd dna, r.vector("ShapeDNA", 4096));
    if (dna.size() > o.shape_dna_count) return Status(ErrorCode::kParseError, "features: ShapeDNA longer than its option");
    f.shape_dna = std::move(dna);
    TS_ASSIGN_OR_RETURN(Eigen::VectorXd adf, r.vector("ADF signature", kAdfSignatureSize));
    if (adf.size() != 0 && adf.size() != kAdfSignatureSize) return Status(ErrorCode::kParseError, "ADF signature of the wrong length");
    if (adf.size() != 0) f.adf_signature = std::move(adf);
  }
  return f;
}

std::vector<std::uint8_t> serialize_features(const ShapeFeatures& features, const FeatureOptions& options) {
  ByteWriter w;
  write_format_header(w, kFeatureBlobFormat, options);
  write_shape_features(w, features);
  w.crc();
  return w.take();
}

Result<FeatureBlob> deserialize_features(std::span<const std::uint8_t> bytes, const Limits& limits) {
  TS_RETURN_IF_ERROR(check_limit("feature blob size", bytes.size(), limits.max_input_bytes));
  ByteReader r(bytes, "feature blob");
  FeatureBlob blob;
  TS_RETURN_IF_ERROR(read_format_header(r, kFeatureBlobFormat, blob.options).status());
  TS_ASSIGN_OR_RETURN(blob.features, read_shape_features(r, blob.options));
  TS_RETURN_IF_ERROR(r.finish());
  return blob;
}

std::string feature_options_key(const FeatureOptions& o) {
  return "outline=" + std::to_string(o.outline) + " descriptors=" + std::to_string(o.descriptors) + " spectral=" + std::to_string(o.spectral) +
         " samples=" + std::to_string(o.outline_samples) + " ctiw=" + std::to_string(o.ctiw_resolution) + " dna=" +
         std::to_string(o.shape_dna_count) + " base=" + std::to_string(o.descriptor_base_points) + " bins=" + std::to_string(o.descriptor_bins) +
         " seed=" + std::to_string(o.seed);
}

}  // namespace turnstyle
