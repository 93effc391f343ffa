name: corpus course
road: {width: 4.0}
segments:
  - straight: {length: 100.0}
description: "pisté"
