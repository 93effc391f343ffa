duration: 1.0
description: "départ"
