// app/handoff.hpp - the bounded hand-off between doppel-host's threads.
//
// BoundedQueue<T> holds at most `capacity` items. push() never blocks: when
// the queue is full it drops the oldest item and counts it, so a slow
// consumer (the renderer, a stalled step thread) never stalls the producer
// (reception). A capacity of 1 is a latest-value mailbox. Thread-safe: any
// number of producers and consumers.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

namespace doppel::app {

template <class T>
class BoundedQueue {
public:
	// Throws std::invalid_argument for a capacity of 0.
	explicit BoundedQueue(size_t capacity) : capacity_(capacity)
	{
		if (capacity == 0)
			throw std::invalid_argument("BoundedQueue: capacity must be at least 1");
	}

	// Adds v at the back; when full, the oldest item is dropped first.
	// Returns false when an item was dropped. After close() the item is
	// discarded (and not counted).
	bool push(T v)
	{
		bool kept = true;
		{
			std::lock_guard<std::mutex> l(m_);
			if (closed_)
				return true;
			if (q_.size() >= capacity_) {
				q_.pop_front();
				++dropped_;
				kept = false;
			}
			q_.push_back(std::move(v));
			++pushed_;
		}
		cv_.notify_one();
		return kept;
	}

	// The oldest item, without waiting.
	std::optional<T> tryPop()
	{
		std::lock_guard<std::mutex> l(m_);
		return takeLocked();
	}

	// The oldest item, waiting up to timeout for one; nullopt on timeout
	// or when the queue is closed and empty.
	std::optional<T> popFor(std::chrono::milliseconds timeout)
	{
		std::unique_lock<std::mutex> l(m_);
		cv_.wait_for(l, timeout, [&] { return !q_.empty() || closed_; });
		return takeLocked();
	}

	// Everything queued, oldest first.
	std::vector<T> drain()
	{
		std::lock_guard<std::mutex> l(m_);
		std::vector<T> out;
		out.reserve(q_.size());
		while (!q_.empty()) {
			out.push_back(std::move(q_.front()));
			q_.pop_front();
		}
		return out;
	}

	// No more items: waiting consumers wake up, later pushes are ignored.
	void close()
	{
		{
			std::lock_guard<std::mutex> l(m_);
			closed_ = true;
		}
		cv_.notify_all();
	}
	bool closed() const
	{
		std::lock_guard<std::mutex> l(m_);
		return closed_;
	}
	uint64_t pushed() const
	{
		std::lock_guard<std::mutex> l(m_);
		return pushed_;
	}
	// Items dropped because the queue was full.
	uint64_t dropped() const
	{
		std::lock_guard<std::mutex> l(m_);
		return dropped_;
	}
	size_t size() const
	{
		std::lock_guard<std::mutex> l(m_);
		return q_.size();
	}
	size_t capacity() const { return capacity_; }

private:
	std::optional<T> takeLocked()
	{
		if (q_.empty())
			return std::nullopt;
		std::optional<T> v(std::move(q_.front()));
		q_.pop_front();
		return v;
	}

	const size_t capacity_;
	mutable std::mutex m_;
	std::condition_variable cv_;
	std::deque<T> q_;
	bool closed_ = false;
	uint64_t pushed_ = 0, dropped_ = 0;
};

} // namespace doppel::app
