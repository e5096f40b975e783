<?xml version="1.0"?><!-- test stand-in for a QoS profiles file; never parsed --><dds/>
