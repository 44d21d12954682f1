# A golden-image suite split over a GitHub Actions matrix of four jobs, and the one summary
# after them. The matrix gives each job its shard explicitly: --shard I/4.
name: golden images
on: [push, pull_request]
jobs:
  golden:
    runs-on: ubuntu-24.04
    strategy:
      fail-fast: false       # let every shard finish, so the summary sees them all
      matrix:
        shard: [0, 1, 2, 3]
    env:
      VK_DRIVER_FILES: /usr/share/vulkan/icd.d/lvp_icd.x86_64.json
      NODEVICE_SELECT: "1"
      SHEEN_VALIDATE: "1"
    steps:
      - uses: actions/checkout@v4
      - run: sudo apt-get update && sudo apt-get install -y mesa-vulkan-drivers libvulkan1 vulkan-validationlayers
      # Install sheen here (see docs/ci.md for a cached build).
      - run: sheen test tests/goldens --shard ${{ matrix.shard }}/4 --artifacts sheen-artifacts
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: sheen-shard-${{ matrix.shard }}
          path: sheen-artifacts
          include-hidden-files: true   # the manifest lives in sheen-artifacts/.sheen/
  summary:
    needs: golden
    if: always()
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/download-artifact@v4
        with:
          pattern: sheen-shard-*
          path: shards
      # Install sheen here too; the merge renders nothing and needs no Vulkan device.
      - run: sheen test merge shards/* --junit sheen-junit.xml
