// net::OwnedFd: the descriptor is closed exactly once, by whoever owns it last.

#include <fcntl.h>
#include <unistd.h>

#include <utility>

#include <gtest/gtest.h>

#include "mocap/net/owned_fd.hpp"

namespace mocap::net {
namespace {

bool is_open_descriptor(int fd) { return ::fcntl(fd, F_GETFD) != -1; }

// Both ends of a pipe; the write end is closed by the caller.
int open_read_end(int& write_end) {
  int ends[2] = {-1, -1};
  EXPECT_EQ(::pipe(ends), 0);
  write_end = ends[1];
  return ends[0];
}

TEST(OwnedFd, ClosesWhenItGoesAway) {
  int write_end = -1;
  const int fd = open_read_end(write_end);
  {
    const OwnedFd owned(fd);
    EXPECT_TRUE(owned.is_open());
    EXPECT_EQ(owned.get(), fd);
  }
  EXPECT_FALSE(is_open_descriptor(fd));
  ::close(write_end);
}

TEST(OwnedFd, MoveHandsOverWithoutClosing) {
  int write_end = -1;
  const int fd = open_read_end(write_end);
  OwnedFd first(fd);
  OwnedFd second(std::move(first));
  EXPECT_FALSE(first.is_open());  // a moved-from OwnedFd holds nothing
  EXPECT_EQ(second.get(), fd);
  EXPECT_TRUE(is_open_descriptor(fd));

  // Move-assigning closes what the target held.
  OwnedFd third(write_end);
  third = std::move(second);
  EXPECT_EQ(third.get(), fd);
  EXPECT_FALSE(is_open_descriptor(write_end));
  EXPECT_TRUE(is_open_descriptor(fd));
}

TEST(OwnedFd, ReleaseAndReset) {
  int write_end = -1;
  const int fd = open_read_end(write_end);
  OwnedFd owned(fd);
  EXPECT_EQ(owned.release(), fd);
  EXPECT_FALSE(owned.is_open());
  EXPECT_TRUE(is_open_descriptor(fd));  // the caller owns it now

  owned.reset(fd);
  owned.reset(write_end);  // closes fd, holds write_end
  EXPECT_FALSE(is_open_descriptor(fd));
  EXPECT_TRUE(is_open_descriptor(write_end));
  owned.reset();
  EXPECT_FALSE(is_open_descriptor(write_end));
  EXPECT_FALSE(owned.is_open());
}

}  // namespace
}  // namespace mocap::net
