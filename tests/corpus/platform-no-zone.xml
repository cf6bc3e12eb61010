<?xml version='1.0'?>
<platform version="4.1"/>
