# A golden-image suite split over four GitLab jobs, and the one summary after them.
# `parallel: 4` runs the job four times with CI_NODE_INDEX = 1..4 and CI_NODE_TOTAL = 4,
# which `--shard auto` reads (GitLab counts from 1; sheen's shards from 0). Each job keeps
# its own artifacts folder: its manifest, its JUnit file and the images of its failures.
stages: [test, report]

golden:
  stage: test
  image: debian:12
  parallel: 4
  variables:
    VK_DRIVER_FILES: /usr/share/vulkan/icd.d/lvp_icd.x86_64.json   # lavapipe only
    NODEVICE_SELECT: "1"
    SHEEN_VALIDATE: "1"
  before_script:
    - apt-get update -qq && apt-get install -y -qq --no-install-recommends libvulkan1 mesa-vulkan-drivers vulkan-validationlayers
  script:
    # sheen installed beforehand (a cached build, or an image that has it).
    - sheen test tests/goldens --shard auto --artifacts "sheen-artifacts/$CI_NODE_INDEX"
  artifacts:
    when: always
    paths: [sheen-artifacts/]
    reports:
      junit: sheen-artifacts/*/junit-shard-*.xml

golden-summary:
  stage: report
  image: debian:12
  needs:
    - job: golden
      artifacts: true
  when: always
  script:
    # One table and closing line for the four shards; fails naming any case no shard ran.
    - sheen test merge sheen-artifacts/* --junit sheen-junit.xml
  artifacts:
    when: always
    reports:
      junit: sheen-junit.xml
