#include "turnstyle/bridge/session_loop.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include "turnstyle/bridge/scan_result.h"

namespace turnstyle::bridge {

SessionLoop::SessionLoop(Journal& journal, Link& link, ScanProcessor process, ResultCallback on_result,
                         SessionLoopOptions options)
    : link_(link),
      process_(std::move(process)),
      on_result_(std::move(on_result)),
      options_(std::move(options)),
      receiver_(
          journal,
          [this](const JournalRecord& scan) {
            queue_scan(scan);
            return std::string();  // the result follows from a worker
          },
          [this] {
            ReceiverOptions r = options_.receiver;
            r.has_room = [this] { return has_room(); };
            return r;
          }(),
          [this](const JournalGroupEnd& end) { group_ended(end); }),
      journal_(journal) {
  options_.queue_capacity = std::max<std::size_t>(options_.queue_capacity, 1);
  // Host group ids continue after the journal's (a second session into one journal).
  for (const JournalRecord& r : journal.recovered().records) {
    if (r.group & kHostGroupBit) next_host_group_ = std::max(next_host_group_, r.group + 1);
  }
  for (const JournalGroupEnd& g : journal.recovered().group_ends) {
    if (g.group & kHostGroupBit) next_host_group_ = std::max(next_host_group_, g.group + 1);
  }
  const unsigned n = std::max(1u, options_.workers);
  for (unsigned i = 0; i < n; ++i) workers_.emplace_back([this] { work(); });
}

SessionLoop::~SessionLoop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  room_.notify_all();
  for (auto& t : workers_) t.join();
}

bool SessionLoop::has_room() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (options_.wait_for_room) room_.wait(lock, [&] { return stopping_ || queue_.size() < options_.queue_capacity; });
  return queue_.size() < options_.queue_capacity;
}

std::vector<std::pair<std::uint64_t, double>> SessionLoop::distances_to_group(std::uint64_t group, std::uint64_t scan_id,
                                                                               const GroupMember& member) {
  std::vector<std::pair<std::uint64_t, std::shared_ptr<const GroupMember>>> earlier;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& finished = finished_members_[group];
    if (finished.size() >= options_.max_group_scans) return {};
    earlier = finished;
    finished.emplace_back(scan_id, std::make_shared<const GroupMember>(member));
  }
  // Two scans finishing at once miss each other's pair; the decision computes those few.
  std::vector<std::pair<std::uint64_t, double>> out;
  for (const auto& [id, other] : earlier) {
    auto d = options_.member_distance(member, *other);
    if (d.ok()) out.emplace_back(id, *d);
  }
  return out;
}

void SessionLoop::work() {
  while (true) {
    JournalRecord scan;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      scan = std::move(queue_.front());
      queue_.pop_front();
      ++busy_workers_;
    }
    room_.notify_one();
    ProcessedScan out;
    auto threw = [&](const std::string& why) {
      out = ProcessedScan(error_result_json(scan.scan_id, why));
      out.error = why;
    };
    try {
      out = process_(scan);
    } catch (const std::exception& e) {
      threw(std::string("processing threw: ") + e.what());
    } catch (...) {
      threw("processing threw");
    }
    std::vector<std::pair<std::uint64_t, double>> distances;
    if (options_.member_distance && scan.group != 0 && out.member) distances = distances_to_group(scan.group, scan.scan_id, *out.member);
    std::lock_guard<std::mutex> lock(mutex_);
    done_.push_back(Done{scan.scan_id, scan.group, std::move(out), std::move(distances)});
    --busy_workers_;
    ++processed_;
  }
}

SessionLoop::OpenGroup& SessionLoop::group(std::uint64_t id) {
  auto it = groups_.find(id);
  if (it != groups_.end()) return it->second;
  if (groups_.size() >= std::max<std::size_t>(options_.max_open_groups, 1)) {
    // Bounded memory: the group open longest (not ended) goes; its end will say so.
    auto oldest = groups_.end();
    for (auto g = groups_.begin(); g != groups_.end(); ++g) {
      if (!g->second.ended && (oldest == groups_.end() || g->second.opened < oldest->second.opened)) oldest = g;
    }
    if (oldest != groups_.end()) {
      dropped_.push_back(oldest->first);
      if (dropped_.size() > 1024) dropped_.pop_front();
      if (oldest->first == host_group_) host_group_ = 0, receiver_.set_host_group(0);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        finished_members_.erase(oldest->first);
      }
      groups_.erase(oldest);
    }
  }
  OpenGroup& g = groups_[id];
  g.opened = opened_++;
  return g;
}

void SessionLoop::queue_scan(const JournalRecord& scan) {
  // A scan stored after its group's end (a stale resend of one its sender gave up on) is not
  // part of the group: the decision, live and replayed, has the scans stored before the end.
  const bool dropped = std::find(dropped_.begin(), dropped_.end(), scan.group) != dropped_.end();
  if (scan.group != 0 && !dropped && !journal_.group_end_of(scan.group)) {
    OpenGroup& g = group(scan.group);
    g.waiting.push_back(scan.scan_id);
    ++g.stored;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  queue_.push_back(scan);
  peak_queue_ = std::max(peak_queue_, queue_.size());
  wake_.notify_one();
}

void SessionLoop::group_ended(const JournalGroupEnd& end) {
  if (std::find(dropped_.begin(), dropped_.end(), end.group) != dropped_.end()) {
    if (!options_.decide) return;
    ++decisions_;
    if (options_.on_decision) {
      options_.on_decision(end.group, "{\"version\":" + std::to_string(kGroupDecisionVersion) + ",\"type\":\"group_error\",\"group\":" +
                                          std::to_string(end.group) + ",\"error\":" +
                                          json_quote("the session dropped this group from memory: more than " +
                                                     std::to_string(options_.max_open_groups) +
                                                     " groups were open at once; replaying the journal decides it") +
                                          "}");
    }
    return;
  }
  OpenGroup& g = group(end.group);
  g.ended = true;
  g.group.end = end;
  if (!options_.decide) return;
  // Scans of the group stored before this session (the host restarted within the group) are
  // in the journal, not in memory: they are processed again so that the decision has them.
  for (const JournalRecord& r : journal_.recovered().records) {
    if (r.group != end.group || std::find(g.waiting.begin(), g.waiting.end(), r.scan_id) != g.waiting.end()) continue;
    const bool known = std::find(g.group.scan_ids.begin(), g.group.scan_ids.end(), r.scan_id) != g.group.scan_ids.end() ||
                       std::any_of(g.group.failed.begin(), g.group.failed.end(), [&](const auto& f) { return f.first == r.scan_id; });
    if (known) continue;
    g.waiting.push_back(r.scan_id);
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(r);
    wake_.notify_one();
  }
}

void SessionLoop::decide_ready() {
  for (auto it = groups_.begin(); it != groups_.end();) {
    OpenGroup& g = it->second;
    if (!g.ended || !g.waiting.empty()) {
      ++it;
      continue;
    }
    // Members in scan order: the decision does not depend on the order results came in.
    SessionGroup& group = g.group;
    std::vector<std::size_t> order(group.scan_ids.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return group.scan_ids[a] < group.scan_ids[b]; });
    SessionGroup sorted{group.end, {}, {}, std::move(group.failed), {}};
    for (std::size_t i : order) {
      sorted.scan_ids.push_back(group.scan_ids[i]);
      sorted.members.push_back(std::move(group.members[i]));
    }
    std::sort(sorted.failed.begin(), sorted.failed.end());
    if (!g.distances.empty()) {
      const auto q = static_cast<Eigen::Index>(sorted.scan_ids.size());
      sorted.member_distances = Eigen::MatrixXd::Constant(q, q, std::numeric_limits<double>::quiet_NaN());
      for (Eigen::Index a = 0; a < q; ++a) {
        for (Eigen::Index b = 0; b < a; ++b) {
          const auto lo = std::min(sorted.scan_ids[static_cast<std::size_t>(a)], sorted.scan_ids[static_cast<std::size_t>(b)]);
          const auto hi = std::max(sorted.scan_ids[static_cast<std::size_t>(a)], sorted.scan_ids[static_cast<std::size_t>(b)]);
          if (const auto at = g.distances.find({lo, hi}); at != g.distances.end()) sorted.member_distances(a, b) = sorted.member_distances(b, a) = at->second;
        }
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      finished_members_.erase(it->first);
    }
    if (options_.decide) {
      for (const std::string& line : options_.decide(sorted)) {
        ++decisions_;
        if (options_.on_decision) options_.on_decision(it->first, line);
      }
    }
    it = groups_.erase(it);
  }
}

Result<std::uint64_t> SessionLoop::begin_group(std::string name) {
  if (name.size() > kMaxGroupNameBytes) return Status(ErrorCode::kInvalidArgument, "group name over 255 bytes");
  if (host_group_ != 0) TS_RETURN_IF_ERROR(end_group(host_group_));
  host_group_ = next_host_group_++;
  group(host_group_).host_name = std::move(name);
  receiver_.set_host_group(host_group_);
  return host_group_;
}

Status SessionLoop::end_group(std::uint64_t group) {
  if (group == 0) return Status(ErrorCode::kInvalidArgument, "group 0 is no group");
  if (journal_.group_end_of(group)) return Status();  // ended already
  const auto it = groups_.find(group);
  if (group & kHostGroupBit) {
    if (it == groups_.end()) return Status(ErrorCode::kNotFound, "no open host group " + std::to_string(group));
    if (group == host_group_) host_group_ = 0, receiver_.set_host_group(0);
  }
  const std::uint32_t stored = it != groups_.end() ? it->second.stored : 0;
  const std::string name = it != groups_.end() ? it->second.host_name : std::string();
  TS_RETURN_IF_ERROR(receiver_.end_group(JournalGroupEnd{group, name, stored, 0}));
  decide_ready();
  return Status();
}

std::size_t SessionLoop::pending_groups() const {
  return static_cast<std::size_t>(std::count_if(groups_.begin(), groups_.end(), [](const auto& g) { return g.second.ended; }));
}

Status SessionLoop::poll() {
  TS_RETURN_IF_ERROR(receiver_.poll(link_));
  std::deque<Done> finished;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished.swap(done_);
  }
  for (Done& d : finished) {
    if (d.group != 0 && groups_.count(d.group)) {
      OpenGroup& g = groups_[d.group];
      g.waiting.erase(std::remove(g.waiting.begin(), g.waiting.end(), d.scan_id), g.waiting.end());
      if (!options_.decide) {
        // no decisions: nothing of the scan is kept
      } else if (d.out.member && g.group.members.size() >= options_.max_group_scans) {
        g.group.failed.emplace_back(d.scan_id, "not kept: the group holds " + std::to_string(options_.max_group_scans) + " scans already");
      } else if (d.out.member) {
        for (const auto& [other, distance] : d.distances) g.distances[{std::min(other, d.scan_id), std::max(other, d.scan_id)}] = distance;
        g.group.scan_ids.push_back(d.scan_id);
        g.group.members.push_back(std::move(*d.out.member));
      } else {
        g.group.failed.emplace_back(d.scan_id, d.out.error.empty() ? "not classified (no model)" : d.out.error);
      }
    }
    if (d.out.json.empty()) continue;
    receiver_.send_result(link_, d.scan_id, d.out.json);
    if (on_result_) on_result_(d.scan_id, d.out.json);
  }
  decide_ready();
  return Status();
}

Status SessionLoop::run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) {
    TS_RETURN_IF_ERROR(poll());
    std::this_thread::sleep_for(std::chrono::microseconds(options_.idle_sleep_us));
  }
  return Status();
}

bool SessionLoop::finish(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (true) {
    if (!poll().ok()) return false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.empty() && busy_workers_ == 0 && done_.empty()) return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(options_.idle_sleep_us));
  }
}

std::uint64_t SessionLoop::processed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return processed_;
}

std::size_t SessionLoop::peak_queue() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_queue_;
}

}  // namespace turnstyle::bridge
