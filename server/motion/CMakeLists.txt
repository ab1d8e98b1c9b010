# mocap::motion, in two parts (docs/architecture.md):
#   runtime/  mocap::motion_runtime: skeleton, clips in their played forms, the sampler and FK;
#             no allocation per call, GLM only. What a program that plays clips links.
#   offline/  the rest of mocap::motion: ASF/AMC readers and writers, fitting, loop building,
#             retargeting, multilevel splines, synthesis (Eigen inside the fitters).
# mocap::motion is the offline library, which links the runtime one publicly, so a program that
# builds clips links mocap::motion and gets both. runtime/ never sees offline/'s headers, and
# mocap_motion_runtime_check links every runtime object with nothing else: the build fails if
# the runtime part reaches into the offline one.
add_subdirectory(runtime)
add_subdirectory(offline)
