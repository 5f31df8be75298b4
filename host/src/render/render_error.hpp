// render/render_error.hpp - the one exception type of doppel::render: a GL
// context that cannot be made, a shader that does not compile, a file that
// cannot be written. what() is a one-line message naming the thing.
#pragma once

#include <stdexcept>
#include <string>

namespace doppel::render {

class RenderError : public std::runtime_error {
public:
	explicit RenderError(const std::string &what) : std::runtime_error(what) {}
};

} // namespace doppel::render
