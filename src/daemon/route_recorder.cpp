#include "route_recorder.h"

#include "divsnav/common/clock.h"

namespace divsnav::daemon {

RouteRecorder::RouteRecorder(RouteStore& store, const nav::RouteParams& params,
                             double camera_hfov_deg, double checkpoint_m, std::size_t max_frames)
    : params_(params),
      meta_template_(makeRouteMeta(params, 0)),
      writer_(store, max_frames, checkpoint_m) {
  meta_template_.camera_hfov_deg = camera_hfov_deg;
}

void RouteRecorder::push(const RecorderItem& item) {
  if (ring_.tryPush(item)) {
    bell_.ring();
  } else {
    lost_.fetch_add(1, std::memory_order_relaxed);
  }
}

void RouteRecorder::begin(const RouteName& name, std::int64_t now_ns) {
  RecorderItem item;
  item.kind = RecorderItem::Kind::kBegin;
  item.name = name;
  item.teach = ++begun_;
  item.time_ns = now_ns;
  push(item);
}

void RouteRecorder::startView(const nav::StartView& view) {
  NumberedStartView numbered;
  numbered.teach = begun_;
  numbered.view = view;
  (void)start_view_.write(numbered);
}

void RouteRecorder::takeStartView() {
  if (!writing_ || have_start_view_ || start_view_.read(taken_) == 0 || taken_.teach != teach_) {
    return;
  }
  writer_.setStartView(taken_.view);
  have_start_view_ = true;
}

void RouteRecorder::frame(const nav::Route& route, std::size_t profile_index) {
  RecorderItem item;
  item.kind = RecorderItem::Kind::kFrame;
  item.record = route.record(profile_index);
  push(item);
}

void RouteRecorder::end(bool complete, std::int64_t now_ns) {
  RecorderItem item;
  item.kind = RecorderItem::Kind::kEnd;
  item.complete = complete;
  item.time_ns = now_ns;
  push(item);
}

void RouteRecorder::handle(const RecorderItem& item) {
  switch (item.kind) {
    case RecorderItem::Kind::kBegin: {
      if (writing_) {
        writer_.abandon();
      }
      name_ = item.name.data();
      teach_ = item.teach;
      have_start_view_ = false;
      RouteMeta meta = meta_template_;
      meta.created_unix_ns = common::realtimeNowNs();
      meta.complete = false;
      lost_at_begin_ = lost();
      begin_error_.clear();
      if (auto e = writer_.begin(name_, params_, meta)) {
        begin_error_ = *e;  // reported with the teach's end, like every outcome
        writing_ = false;
        return;
      }
      writing_ = true;
      return;
    }
    case RecorderItem::Kind::kFrame:
      if (!writing_) {
        return;
      }
      takeStartView();
      if (!writer_.add(item.record)) {
        lost_.fetch_add(1, std::memory_order_relaxed);  // the route is full: saved incomplete
        return;
      }
      if (writer_.checkpointDue()) {
        (void)writer_.checkpoint();  // a failed checkpoint is retried at the next one
      }
      return;
    case RecorderItem::Kind::kEnd: {
      // Every end gives an outcome (the control thread waits for it), written or not.
      std::optional<std::string> error;
      const bool complete = item.complete && lost() == lost_at_begin_;
      takeStartView();
      if (writing_) {
        error = complete ? writer_.finish() : writer_.checkpoint();
      } else {
        error = begin_error_.empty() ? std::string("the teach had not begun") : begin_error_;
      }
      writing_ = false;
      TeachOutcome o;
      o.name = name_;
      o.saved = !error;
      o.complete = complete;
      o.length_m = writer_.route().length_m();
      o.frames = writer_.route().profileSize();
      o.error = error.value_or("");
      std::lock_guard lock(outcome_mutex_);
      o.sequence = outcome_.sequence + 1;
      outcome_ = o;
      return;
    }
  }
}

void RouteRecorder::run(const std::atomic<bool>& stop) {
  for (;;) {
    heartbeat_.fetch_add(1, std::memory_order_relaxed);
    const std::uint32_t seen = bell_.seen();
    RecorderItem item;
    bool any = false;
    while (ring_.tryPop(item)) {
      handle(item);
      any = true;
    }
    if (!any && stop.load(std::memory_order_acquire)) {
      break;
    }
    if (!any) {
      (void)bell_.waitFor(seen, 100'000'000);
    }
  }
  if (writing_) {
    // Stopped mid-teach without an end (should not happen: shutdown ends the teach first).
    (void)writer_.checkpoint();
    writing_ = false;
  }
}

TeachOutcome RouteRecorder::outcome() const {
  std::lock_guard lock(outcome_mutex_);
  return outcome_;
}

}  // namespace divsnav::daemon
