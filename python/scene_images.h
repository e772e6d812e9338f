#pragma once

// The embodiment library's SceneImages (python/embodiment.h): sim::Renderer views of the scenes
// of one navGraphPath, for MatterSim's state.rgb and state.depth.

#include <memory>

#include "python/embodiment.h"

namespace navbridge::python {

/// See EmbodimentLibrary::makeImages.
std::unique_ptr<SceneImages> makeSceneImages(const EmbodimentOptions& options);

}  // namespace navbridge::python
